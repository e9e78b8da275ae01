// Wii Remote tilt -> two rate commands in [-1, 1] (the remote is an
// incremental pointing device: tilt gives a velocity, never a position).
//
// Axis convention (Bluepad32 raw counts, ~100 per g, centred at 0; the
// accelerometer measures the reaction to gravity, so "up" reads positive):
//   +Z out of the button face: flat, buttons up, at rest reads z ~ +100.
//   +Y toward the expansion-port (rear) end, +X toward the left side when
//   the remote is held pointing forward, buttons up (wiibrew's calibration
//   positions: "IR end down measures Y", "left side up measures X").
//   Under that assumption, with the remote tilted from flat:
//     pitch = atan2(-y, z)   > 0 when the nose (IR end) is raised
//     roll  = atan2(-x, z)   > 0 when rolled to the left (left side down)
// THE SIGNS ARE UNVERIFIED ON HARDWARE: if nose-up or roll-left reads
// negative on the telemetry (TeleopOutput.tilt), set invert_pitch /
// invert_roll (settings tilt.inv_pitch / tilt.inv_roll). Roll from x/z alone grows by 1/cos(pitch) when
// the remote is also pitched; with a rest pose near flat and tilts <= ~35
// deg that coupling is small and it keeps both angles defined at rest.
//
// Pipeline per tick: gravity vector low-pass (first order, cut-off fc, the
// tick's dt: alpha = 1 - exp(-2 pi fc dt), so the step response reaches
// 63 % after tau = 1/(2 pi fc)) -> pitch/roll -> minus the rest pose
// (captured at mode entry, re-center, (re)connection) -> per-axis dead zone
// and linear ramp to +-1 at tilt_full_deg. Per axis (not radial) so the
// operator can drive one axis without leaking into the other.
#pragma once

#include <cstdint>

namespace wiiarm {

// The estimator's settings (device parameters, fields of TeleopConfig).
struct TiltConfig {
  float deadzone_deg = 6.f;   // tilt below this (from the rest pose) is ignored
  float full_deg = 35.f;      // tilt that gives full speed (> dead zone)
  float filter_hz = 4.f;      // low-pass cut-off on the gravity vector; <= 0: unfiltered
  bool invert_pitch = false;
  bool invert_roll = false;
};

struct TiltCommand {
  float pitch = 0.f;      // [-1, 1], + = nose raised (after invert_pitch)
  float roll = 0.f;       // [-1, 1], + = rolled left (after invert_roll)
  float pitch_deg = 0.f;  // filtered tilt relative to the rest pose, degrees
  float roll_deg = 0.f;
  bool valid = false;     // false: no usable accelerometer data, commands are 0
};

// Everything the estimator remembers between ticks (teleop_snapshot.h).
struct TiltState {
  float g[3] = {0.f, 0.f, 0.f};
  bool seeded = false;
  bool rest_pending = true;
  bool have_angles = false;
  float pitch_abs = 0.f, roll_abs = 0.f;
  float rest_pitch = 0.f, rest_roll = 0.f;
  TiltCommand cmd{};
};

class TiltEstimator {
 public:
  // Below this filtered |g| (counts, ~0.25 g) the direction of gravity is
  // meaningless (free fall, a zero/garbage report): commands go to 0.
  static constexpr float kMinGravityCounts = 25.f;

  // Out-of-range values fall back to the defaults above (the same rules
  // as the parameter table: dead zone in [0, 90), full above the dead zone).
  void configure(const TiltConfig& cfg);

  // Forget the filter (connection, accel mode toggled): the next valid sample
  // seeds it without a start-up transient and becomes the rest pose.
  void reset();
  // The current filtered attitude becomes the rest pose (commands -> 0 now).
  // Before any valid sample, the first one is used.
  void captureRest();

  // One control tick: latest accel counts (zero-order hold between reports).
  const TiltCommand& update(const int16_t accel[3], bool accel_valid, float dt);
  const TiltCommand& command() const { return cmd_; }

  // Filtered gravity vector, counts (x, y, z).
  const float* gravity() const { return g_; }
  // Absolute filtered angles (after invert), degrees; for diagnostics.
  float pitchDeg() const { return pitch_abs_; }
  float rollDeg() const { return roll_abs_; }

  // The filter and rest pose (not the configuration: configure() sets that).
  TiltState state() const;
  void setState(const TiltState& st);

  // Dead zone and ramp: 0 for |a| <= dead, sign(a) (|a|-dead)/(full-dead)
  // above, saturated at 1 for |a| >= full. Continuous at the dead-zone edge.
  static float shape(float rel_deg, float dead_deg, float full_deg);

 private:
  void recompute();

  float dead_deg_ = 6.f, full_deg_ = 35.f, filter_hz_ = 4.f;
  bool invert_pitch_ = false, invert_roll_ = false;

  float g_[3] = {0.f, 0.f, 0.f};  // filtered gravity, counts
  bool seeded_ = false;           // g_ holds real data
  bool rest_pending_ = true;      // capture the rest pose from the next valid sample
  bool have_angles_ = false;      // |g_| large enough for the angles to mean anything
  float pitch_abs_ = 0.f, roll_abs_ = 0.f;
  float rest_pitch_ = 0.f, rest_roll_ = 0.f;
  TiltCommand cmd_{};
};

}  // namespace wiiarm
