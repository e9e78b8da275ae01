// One simulated bus servo (an STS3215 or a Dynamixel X) behind its control
// table: the host's writes land in the table's bytes (addresses, sizes and
// signs from bus_registers.h), the model reads its goal, speed and
// acceleration from there and writes its present position, speed, load,
// voltage and temperature back. For the twin and the tests; portable C++,
// no heap, float (never double).
//
// Motion: toward the goal (clamped to the position limits) with the
// servo's speed and acceleration limits (STS Goal_Speed steps/s and
// Acceleration x100 steps/s^2; DXL Profile_Velocity x0.229 rev/min and
// Profile_Acceleration x214.577 rev/min^2; 0 = the model's own maximum).
// A virtual obstacle, a stall or a hand holding it stops it: the load then
// rises with the distance still to go (0.1 % a unit, up to 1000) and heats
// the servo, which cools toward the ambient temperature.
#pragma once

#include <cstdint>

#include "wiiarm/bus_registers.h"

namespace wiiarm {
namespace servo_bus {

class SimServo {
 public:
  static constexpr uint16_t kTableBytes = 256;
  // The model's own limits (STS3215 at 12 V: ~0.2 s/60 deg; XL430: 57 rev/min).
  static constexpr float kStsMaxSpeed = 3400.f, kDxlMaxSpeed = 3900.f;  // steps/s
  static constexpr float kMaxAcceleration = 25400.f;                     // steps/s^2
  static constexpr float kAmbientC = 25.f;

  void init(Family f, uint8_t id, int32_t position);
  Family family() const { return family_; }
  uint8_t id() const { return table_[reg(family_, Reg::kId).address]; }

  int32_t get(Reg r) const;
  void set(Reg r, int32_t value);  // as the servo itself would (present values, EEPROM defaults)
  // The host's WRITE: raw bytes at an address. false: outside the table.
  bool writeTable(uint16_t address, const uint8_t* data, uint16_t n);
  bool readTable(uint16_t address, uint8_t* out, uint16_t n) const;

  void step(uint32_t dt_us);
  uint8_t errorBits() const;  // the status packet's ERR
  uint32_t returnDelayUs() const { return 2u * static_cast<uint32_t>(get(Reg::kReturnDelay)); }

  // --- faults and the world ------------------------------------------------
  bool missing = false;          // never answers
  uint8_t corrupt_replies = 0;   // the next n replies go out with a wrong checksum / CRC
  bool stalled = false;          // cannot move (a seized gear, a hand holding it)
  void setObstacle(int32_t lo, int32_t hi) { obstacle_lo_ = lo; obstacle_hi_ = hi; has_obstacle_ = true; }
  void clearObstacle() { has_obstacle_ = false; }
  void setTemperature(float c) { temperature_ = c; }
  void moveByHand(int32_t position);  // torque off: the operator poses it
  float position() const { return position_; }
  float temperature() const { return temperature_; }

 private:
  Family family_ = Family::kSts;
  uint8_t table_[kTableBytes] = {};
  float position_ = 0.f, speed_ = 0.f, load_ = 0.f, temperature_ = kAmbientC;
  bool has_obstacle_ = false;
  int32_t obstacle_lo_ = 0, obstacle_hi_ = 0;
  float speedLimit() const;
  float accelerationLimit() const;
  void publish();
};

}  // namespace servo_bus
}  // namespace wiiarm
