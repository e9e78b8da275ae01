// Time for the twin: simulated (advanced by the main loop -- as fast as the
// host can run, or only when a test says so through the clock control
// channel) or the host's monotonic clock (real time, for the pty console).
#pragma once

#include <chrono>
#include <cstdint>

#include "wiiarm/hal.h"

namespace wiiarm::twin {

class TwinClock final : public Clock {
 public:
  explicit TwinClock(bool realtime) : realtime_(realtime), start_(std::chrono::steady_clock::now()) {}
  uint32_t millis() override { return static_cast<uint32_t>(nowUs() / 1000u); }
  uint32_t micros() override { return static_cast<uint32_t>(nowUs()); }
  void advance(uint32_t ms) { sim_us_ += uint64_t(ms) * 1000u; }
  void advanceUs(uint64_t us) { sim_us_ += us; }
  bool realtime() const { return realtime_; }
  uint64_t nowUs() const {
    if (!realtime_) return sim_us_;
    const auto dt = std::chrono::steady_clock::now() - start_;
    return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(dt).count());
  }

 private:
  bool realtime_;
  std::chrono::steady_clock::time_point start_;
  uint64_t sim_us_ = 0;
};

}  // namespace wiiarm::twin
