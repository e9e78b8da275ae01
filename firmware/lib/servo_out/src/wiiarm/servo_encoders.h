// Serial servo board protocols.
//
// Mini SSC II (Scott Edwards): 3 bytes per servo, `255, id, position`, with
// id and position 0..254 -- 255 is the sync byte and appears nowhere else.
// Lynxmotion SSC-32 / SSC-32U: ASCII `#<ch>P<us>` per servo, several form one
// group command ended by a carriage return, e.g. "#0P1500#1P1200\r".
//
// Both encoders send only the slots whose command changed since it was last
// sent to that channel, most stale first, and stop at the first one that does not fit in the
// byte budget (so a long command is never overtaken by shorter ones: the
// budget delays a servo, it never starves it).
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/send_tracker.h"
#include "wiiarm/servo_frame.h"

namespace wiiarm {

// Each slot's channel, as SendTracker::order() takes them.
struct ServoChannels {
  uint8_t ch[kServoSlots] = {};
};
ServoChannels channelsOf(const ServoFrame& f);

struct EncodeResult {
  size_t bytes = 0;          // written to the buffer
  uint8_t sent_mask = 0;     // slots encoded
  uint8_t pending_mask = 0;  // changed slots left for a later tick (budget)
  uint8_t refused_mask = 0;  // slots the protocol cannot carry (bad channel / value)
};

class MiniSscEncoder {
 public:
  static constexpr uint8_t kSync = 255;
  static constexpr uint8_t kMaxId = 254;
  static constexpr uint8_t kMaxPosition = 254;
  static constexpr size_t kCommandBytes = 3;
  static constexpr size_t kMaxFrameBytes = kCommandBytes * kServoSlots;

  void reset() { tracker_.reset(); }
  // Uses each slot's raw position. budget: bytes the line may take now.
  EncodeResult encode(const ServoFrame& f, size_t budget, uint8_t* out, size_t cap);
  SendTracker& tracker() { return tracker_; }

 private:
  SendTracker tracker_;
};

class Ssc32Encoder {
 public:
  static constexpr uint8_t kMaxChannel = 31;
  static constexpr uint16_t kMinPulseUs = 500;   // SSC-32U user guide: "normally 500-2500"
  static constexpr uint16_t kMaxPulseUs = 2500;
  static constexpr size_t kMaxCommandBytes = 8;  // "#31P2500"
  static constexpr size_t kMaxFrameBytes = kMaxCommandBytes * kServoSlots + 1;

  void reset() { tracker_.reset(); }
  // Uses each slot's pulse width; one group command (with its '\r') or nothing.
  EncodeResult encode(const ServoFrame& f, size_t budget, char* out, size_t cap);
  SendTracker& tracker() { return tracker_; }

 private:
  SendTracker tracker_;
};

// Formats "#<ch>P<us>" into out (no terminator); returns its length (<= 8).
size_t formatSsc32Command(uint8_t channel, uint16_t us, char* out);

// LEDC duty for a hobby-servo pulse: duty counts of 2^resolution_bits per
// period at freq_hz (50 Hz: 20000 us), rounded. 16 bits: 1 count ~ 0.305 us.
uint32_t pwmDutyForPulse(uint16_t pulse_us, uint8_t resolution_bits, uint32_t freq_hz = 50);

}  // namespace wiiarm
