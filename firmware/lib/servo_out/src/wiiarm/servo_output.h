// Joint values + gripper fraction -> servo commands on the selected output
// (output_kinds.h: a Mini SSC II or SSC-32 byte stream through hal.h's
// ServoSerial, or pulse widths through ServoPwm). Call update() once per
// control tick. Nothing here knows a particular board: each kind's row of
// the output table says what it needs and which encoder writes it.
//
// Guarantees: nothing is ever emitted for a refused value (NaN, infinite,
// beyond a calibration point, bad calibration): that servo keeps its last
// command and the refusal shows in status(). Only changed channels are sent;
// serial output stays within the line's byte budget per tick (most stale
// channels first). No heap.
//
// No servo jumps: with speeds configured (the app always gives them), every
// channel's command moves by at most its joint's speed per tick in servo
// units -- counts_per_unit x max_speed x period -- from what that channel
// was last commanded, whatever asks for more: a calibration change with q
// fixed, another arm, a reconfigured channel. Such a ramp shows in
// status().ramping_mask. What each channel was sent survives configure():
// reconfiguring never resets the send schedule or forgets a servo's
// position; only resend() does (the board was power-cycled).
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/hal.h"
#include "wiiarm/joint_types.h"
#include "wiiarm/output_kinds.h"
#include "wiiarm/send_tracker.h"
#include "wiiarm/servo_encoders.h"
#include "wiiarm/servo_frame.h"

namespace wiiarm {

struct ServoOutputConfig {
  OutputKind kind = OutputKind::kNone;
  uint32_t baud = 9600;        // serial boards: the UART's rate (Mini SSC II: 2400 or 9600 by jumper)
  uint32_t period_us = 10000;  // control tick (100 Hz)
  uint8_t pwm_outputs = 8;     // PWM: channels must be below this
  // Fastest a servo's command may move: joint speed (rad/s or m/s, the
  // joint's vmax) and gripper speed (travel fraction/s); 0 = no ramp.
  JointArray max_speed{};
  float gripper_speed = 0.f;
};

bool operator==(const ServoOutputConfig& a, const ServoOutputConfig& b);
bool operator==(const ServoMap& a, const ServoMap& b);

enum class ConfigError : uint8_t {
  kNone = 0,
  kNoSink,            // the kind needs a ServoSerial / ServoPwm the target does not have
  kBadBaud,           // serial kind with baud 0 or period 0
  kBadChannel,        // a channel the protocol / target cannot address
  kDuplicateChannel,  // two servos on one channel
};

const char* configErrorName(ConfigError e);

struct ServoOutputStatus {
  OutputKind kind = OutputKind::kNone;  // active kind (kNone after a config error)
  ConfigError config_error = ConfigError::kNone;
  int8_t config_error_slot = -1;
  // Latest update():
  uint8_t refused_mask = 0;  // slots refused (bit i = slot i, see servo_frame.h)
  uint8_t sent_mask = 0;     // slots sent
  uint8_t pending_mask = 0;  // changed slots waiting for budget
  uint8_t ramping_mask = 0;  // slots whose command is still ramping toward the wanted one
  // Since configure():
  uint32_t updates = 0;
  uint32_t refused_total = 0;  // slot-ticks refused
  uint32_t bytes_total = 0;    // serial bytes written
  CalStatus last_refusal = CalStatus::kOk;
  int8_t last_refused_slot = -1;
};

// Everything but the sinks: computes each tick's frame and what to emit.
class ServoOutputCore {
 public:
  static constexpr size_t kBufferBytes = maxSerialFrameBytes();

  // Validates channels for the kind. What each channel was sent is kept (a
  // channel whose command is unchanged is not sent again; a changed one
  // ramps from where it was). On error the output is disabled (kNone).
  ConfigError configure(const ServoMap& map, const ServoOutputConfig& cfg, bool have_serial, bool have_pwm);
  // One tick: afterwards serialBytes()/pwmWrites() hold what to emit now.
  // hold (an emergency hold): no command moves, a pending ramp waits (and
  // shows in ramping_mask); a servo never commanded yet still gets its first.
  void step(const JointArray& q, float gripper_fraction, bool hold = false);
  // Forget what was sent (e.g. the servo board was power-cycled): everything
  // goes out again on the next update, unramped.
  void resend();

  const uint8_t* serialBytes() const { return buf_; }
  size_t serialLength() const { return serial_len_; }
  const PwmWrite* pwmWrites() const { return pwm_writes_; }
  int pwmWriteCount() const { return pwm_count_; }

  const ServoFrame& frame() const { return frame_; }
  const ServoOutputStatus& status() const { return status_; }
  const ServoMap& map() const { return map_; }
  const ServoOutputConfig& config() const { return cfg_; }

 private:
  ConfigError validate(bool have_serial, bool have_pwm, int8_t* bad_slot) const;
  void noteRefusals(uint8_t mask, bool use_raw);
  // Moves each slot's command toward the frame's at most one tick's ramp;
  // returns the slots still ramping.
  uint8_t rampCommands(SendTracker& tracker, bool use_raw, bool hold);
  float rampPerTick(int slot, bool use_raw) const;  // servo units per tick, 0 = unlimited

  ServoMap map_{};
  ServoOutputConfig cfg_{};
  ServoOutputStatus status_{};
  ServoFrame frame_{};
  // What each kind last sent per channel: one tracker per output kind, so
  // switching kinds and back, or any reconfiguration, forgets nothing.
  SendTracker sent_[kOutputKindCount];
  SerialBudget budget_;
  uint8_t buf_[kBufferBytes] = {};
  size_t serial_len_ = 0;
  PwmWrite pwm_writes_[kServoSlots] = {};
  int pwm_count_ = 0;
};

// The core plus its sinks (hal.h). Either sink may be null (the target
// lacks it); configure() then refuses the kinds that need it.
class ServoOutput : public ServoOutputCore {
 public:
  ServoOutput(ServoSerial* serial, ServoPwm* pwm) : serial_(serial), pwm_(pwm) {}

  ConfigError configure(const ServoMap& map, const ServoOutputConfig& cfg) {
    return ServoOutputCore::configure(map, cfg, serial_ != nullptr, pwm_ != nullptr);
  }

  // One control tick. q: the first map.joints entries; gripper: 0 open .. 1 closed.
  void update(const JointArray& q, float gripper_fraction, bool hold = false);

 private:
  ServoSerial* serial_;
  ServoPwm* pwm_;
};

}  // namespace wiiarm
