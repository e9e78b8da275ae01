#include "wiiarm/bus_sim_servo.h"

#include <cmath>
#include <cstring>

namespace wiiarm {
namespace servo_bus {

void SimServo::init(Family f, uint8_t servo_id, int32_t pos) {
  family_ = f;
  memset(table_, 0, sizeof table_);
  const FamilyInfo& info = familyInfo(f);
  set(Reg::kModelNumber, info.model_number);
  set(Reg::kId, servo_id);
  set(Reg::kBaudRate, f == Family::kSts ? 0 : 3);  // 1 Mbps in both code tables
  set(Reg::kReturnDelay, 0);                       // as LeRobot configures its servos
  set(Reg::kMinPositionLimit, 0);
  set(Reg::kMaxPositionLimit, info.steps_per_turn - 1);
  set(Reg::kMaxTemperature, f == Family::kSts ? 70 : 72);
  set(Reg::kTorqueEnable, 0);
  set(Reg::kPresentVoltage, 120);  // 12.0 V (0.1 V units in both)
  position_ = static_cast<float>(pos);
  speed_ = load_ = 0.f;
  temperature_ = kAmbientC;
  set(Reg::kGoalPosition, pos);
  missing = stalled = has_obstacle_ = false;
  corrupt_replies = 0;
  publish();
}

int32_t SimServo::get(Reg r) const {
  const Register& d = reg(family_, r);
  return d.size == 0 ? 0 : decodeValue(d, table_ + d.address);
}

void SimServo::set(Reg r, int32_t value) {
  const Register& d = reg(family_, r);
  if (d.size != 0) encodeValue(d, value, table_ + d.address);
}

bool SimServo::writeTable(uint16_t address, const uint8_t* data, uint16_t n) {
  if (static_cast<uint32_t>(address) + n > familyInfo(family_).table_bytes) return false;
  memcpy(table_ + address, data, n);
  return true;
}

bool SimServo::readTable(uint16_t address, uint8_t* out, uint16_t n) const {
  if (static_cast<uint32_t>(address) + n > familyInfo(family_).table_bytes) return false;
  memcpy(out, table_ + address, n);
  return true;
}

float SimServo::speedLimit() const {
  if (family_ == Family::kSts) {
    const int32_t v = get(Reg::kGoalSpeed);
    const float s = static_cast<float>(v < 0 ? -v : v);
    return s == 0.f || s > kStsMaxSpeed ? kStsMaxSpeed : s;
  }
  const float s = static_cast<float>(get(Reg::kProfileVelocity)) * (0.229f * 4096.f / 60.f);
  return s == 0.f || s > kDxlMaxSpeed ? kDxlMaxSpeed : s;
}

float SimServo::accelerationLimit() const {
  const float a = family_ == Family::kSts ? static_cast<float>(get(Reg::kAcceleration)) * 100.f
                                          : static_cast<float>(get(Reg::kProfileAcceleration)) * (214.577f * 4096.f / 3600.f);
  return a == 0.f || a > kMaxAcceleration ? kMaxAcceleration : a;
}

void SimServo::moveByHand(int32_t pos) {
  if (get(Reg::kTorqueEnable) == 0) { position_ = static_cast<float>(pos); speed_ = 0.f; publish(); }
}

void SimServo::step(uint32_t dt_us) {
  const float dt = static_cast<float>(dt_us) * 1e-6f;
  float strain = 0.f;  // steps the servo is pushed against what holds it
  if (get(Reg::kTorqueEnable) != 0 && dt > 0.f) {
    float goal = static_cast<float>(get(Reg::kGoalPosition));
    const float lo = static_cast<float>(get(Reg::kMinPositionLimit));
    const float hi = static_cast<float>(get(Reg::kMaxPositionLimit));
    if (lo < hi) goal = goal < lo ? lo : goal > hi ? hi : goal;  // the servo's own limits
    const float err = goal - position_;
    const float vmax = speedLimit(), amax = accelerationLimit();
    // Trapezoidal profile: the fastest speed that can still stop at the goal.
    float want = std::sqrt(2.f * amax * std::fabs(err));
    if (want > vmax) want = vmax;
    if (err < 0.f) want = -want;
    const float dv = amax * dt;
    speed_ = want > speed_ + dv ? speed_ + dv : want < speed_ - dv ? speed_ - dv : want;
    float next = position_ + speed_ * dt;
    if ((err > 0.f && next > goal) || (err < 0.f && next < goal)) { next = goal; speed_ = 0.f; }
    if (stalled) {
      next = position_;
      speed_ = 0.f;
    } else if (has_obstacle_) {
      const float blo = static_cast<float>(obstacle_lo_), bhi = static_cast<float>(obstacle_hi_);
      // The obstacle occupies [lo, hi]: the servo stops at the side it comes from.
      if (position_ <= blo && next > blo) { next = blo; speed_ = 0.f; }
      if (position_ >= bhi && next < bhi) { next = bhi; speed_ = 0.f; }
    }
    position_ = next;
    strain = goal - position_;
    if (std::fabs(strain) < 1.f) strain = 0.f;
  } else if (dt > 0.f) {
    speed_ = 0.f;
  }
  float l = strain * 10.f;  // 100 steps short of the goal: full torque
  l = l > 1000.f ? 1000.f : l < -1000.f ? -1000.f : l;
  load_ = l;
  // Heating with the load, cooling toward the ambient (a 5-minute time constant).
  temperature_ += dt * (0.5f * std::fabs(load_) / 1000.f - (temperature_ - kAmbientC) / 300.f);
  publish();
}

void SimServo::publish() {
  set(Reg::kPresentPosition, static_cast<int32_t>(std::lround(position_)));
  set(Reg::kPresentSpeed, static_cast<int32_t>(std::lround(speed_)));
  set(Reg::kPresentLoad, static_cast<int32_t>(std::lround(load_)));
  set(Reg::kPresentTemperature, static_cast<int32_t>(temperature_ < 0.f ? 0.f : temperature_ > 255.f ? 255.f : temperature_));
  set(Reg::kMoving, speed_ != 0.f ? 1 : 0);
}

uint8_t SimServo::errorBits() const {
  const bool hot = get(Reg::kPresentTemperature) > get(Reg::kMaxTemperature);
  if (!hot) return 0;
  // STS ERRBIT_OVERHEAT 4 (scservo_sdk); DXL bit 7: a hardware alert (details in Hardware_Error_Status).
  return family_ == Family::kSts ? 0x04 : 0x80;
}

}  // namespace servo_bus
}  // namespace wiiarm
