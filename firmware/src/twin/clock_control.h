// The virtual clock's control channel (--virtual-clock): the twin's stdin and
// stdout. Time stands still until a test says how far to go; meanwhile the
// console on the pty is served as usual, so host tools talk to the twin
// while the test steps time deterministically.
//
//   advance MS   run the control loop for MS milliseconds of twin time, then
//                answer "ok T_MS" (T_MS: the twin's clock). Before each tick
//                the twin waits while the console's reader takes what was
//                written, and before answering until it has taken all of it:
//                a reader that keeps up sees every telemetry record. A reader
//                that stalls (kStallMs; kFinalStallMs for the answer), or
//                none, ends the waiting for that request.
//   now          answer "ok T_MS"
//   anything else: "err <what is wrong>"
#pragma once

#include <cstdint>
#include <string>

namespace wiiarm::twin {

class ClockControl {
 public:
  static constexpr uint32_t kStallMs = 500;
  static constexpr uint32_t kFinalStallMs = 50;

  enum class Kind : uint8_t { kNone, kAdvance, kNow, kBad, kClosed };
  struct Request {
    Kind kind = Kind::kNone;
    uint64_t us = 0;    // kAdvance
    std::string error;  // kBad
  };

  ClockControl();  // stdin non-blocking
  // The next complete request line, kNone if there is none yet, kClosed at EOF.
  Request poll();
  void reply(const std::string& line);  // + "\n", flushed

 private:
  std::string buf_;
  bool closed_ = false;
};

}  // namespace wiiarm::twin
