#include "wiiarm/tilt_estimator.h"

#include <cmath>

namespace wiiarm {

namespace {
constexpr float kPi = 3.14159265358979f;
constexpr float kRadToDeg = 180.f / kPi;

// Difference of two angles folded into (-180, 180] so a rest pose near the
// +-180 seam (remote upside down) does not produce a full-speed command.
float wrapDeg(float a) {
  while (a > 180.f) a -= 360.f;
  while (a <= -180.f) a += 360.f;
  return a;
}
}  // namespace

void TiltEstimator::configure(const TiltConfig& raw) {
  const TiltConfig def{};
  TiltConfig c = raw;
  if (!(std::isfinite(c.deadzone_deg) && c.deadzone_deg >= 0.f && c.deadzone_deg < 90.f))
    c.deadzone_deg = def.deadzone_deg;
  if (!(std::isfinite(c.full_deg) && c.full_deg >= 0.f)) c.full_deg = def.full_deg;
  if (c.full_deg < c.deadzone_deg + 0.5f) c.full_deg = c.deadzone_deg + 0.5f;
  if (!std::isfinite(c.filter_hz)) c.filter_hz = def.filter_hz;
  dead_deg_ = c.deadzone_deg;
  full_deg_ = c.full_deg;
  filter_hz_ = c.filter_hz;
  if (invert_pitch_ != c.invert_pitch || invert_roll_ != c.invert_roll) rest_pending_ = true;
  invert_pitch_ = c.invert_pitch;
  invert_roll_ = c.invert_roll;
  recompute();
}

void TiltEstimator::reset() {
  seeded_ = false;
  rest_pending_ = true;
  have_angles_ = false;
  cmd_ = TiltCommand{};
}

void TiltEstimator::captureRest() {
  rest_pending_ = true;
  recompute();
}

TiltState TiltEstimator::state() const {
  TiltState st;
  for (int i = 0; i < 3; ++i) st.g[i] = g_[i];
  st.seeded = seeded_;
  st.rest_pending = rest_pending_;
  st.have_angles = have_angles_;
  st.pitch_abs = pitch_abs_;
  st.roll_abs = roll_abs_;
  st.rest_pitch = rest_pitch_;
  st.rest_roll = rest_roll_;
  st.cmd = cmd_;
  return st;
}

void TiltEstimator::setState(const TiltState& st) {
  for (int i = 0; i < 3; ++i) g_[i] = st.g[i];
  seeded_ = st.seeded;
  rest_pending_ = st.rest_pending;
  have_angles_ = st.have_angles;
  pitch_abs_ = st.pitch_abs;
  roll_abs_ = st.roll_abs;
  rest_pitch_ = st.rest_pitch;
  rest_roll_ = st.rest_roll;
  cmd_ = st.cmd;
}

float TiltEstimator::shape(float rel, float dead, float full) {
  if (!std::isfinite(rel)) return 0.f;
  const float mag = std::fabs(rel);
  if (mag <= dead) return 0.f;
  const float width = full - dead;
  const float v = width > 0.f ? (mag - dead) / width : 1.f;
  const float s = v >= 1.f ? 1.f : v;
  return rel < 0.f ? -s : s;
}

const TiltCommand& TiltEstimator::update(const int16_t accel[3], bool accel_valid, float dt) {
  if (!accel_valid) {
    // Not in accel mode: nothing to steer with. Start afresh when data comes.
    reset();
    return cmd_;
  }
  const float x[3] = {float(accel[0]), float(accel[1]), float(accel[2])};
  if (!seeded_) {
    for (int i = 0; i < 3; ++i) g_[i] = x[i];
    seeded_ = true;
  } else {
    float alpha = 1.f;  // fc <= 0 or a bad dt: unfiltered
    if (filter_hz_ > 0.f && std::isfinite(dt) && dt > 0.f) alpha = 1.f - std::exp(-2.f * kPi * filter_hz_ * dt);
    for (int i = 0; i < 3; ++i) g_[i] += alpha * (x[i] - g_[i]);
  }
  const float norm = std::sqrt(g_[0] * g_[0] + g_[1] * g_[1] + g_[2] * g_[2]);
  have_angles_ = std::isfinite(norm) && norm >= kMinGravityCounts;
  if (have_angles_) {
    pitch_abs_ = std::atan2(-g_[1], g_[2]) * kRadToDeg;
    roll_abs_ = std::atan2(-g_[0], g_[2]) * kRadToDeg;
    if (invert_pitch_) pitch_abs_ = -pitch_abs_;
    if (invert_roll_) roll_abs_ = -roll_abs_;
  }
  recompute();
  return cmd_;
}

void TiltEstimator::recompute() {
  if (!seeded_ || !have_angles_) {
    cmd_ = TiltCommand{};
    return;
  }
  if (rest_pending_) {
    rest_pitch_ = pitch_abs_;
    rest_roll_ = roll_abs_;
    rest_pending_ = false;
  }
  cmd_.valid = true;
  cmd_.pitch_deg = wrapDeg(pitch_abs_ - rest_pitch_);
  cmd_.roll_deg = wrapDeg(roll_abs_ - rest_roll_);
  cmd_.pitch = shape(cmd_.pitch_deg, dead_deg_, full_deg_);
  cmd_.roll = shape(cmd_.roll_deg, dead_deg_, full_deg_);
}

}  // namespace wiiarm
