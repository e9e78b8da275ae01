// A slot's joint value (rad, m, gripper fraction) <-> the servo units of an
// output kind (Mini SSC II positions or pulse widths: output_kinds.h says
// which), the straight line through the slot's two calibration points. The
// governor (safety_governor.h) uses it only to keep a servo where it
// physically is when its calibration, its channel or the arm changes.
#pragma once

#include "wiiarm/output_kinds.h"
#include "wiiarm/servo_frame.h"

namespace wiiarm {

struct SlotLine {
  bool ok = false;  // the calibration maps (two distinct points)
  float value_a = 0.f, value_b = 1.f;
  float units_a = 0.f, units_b = 1.f;
  float toUnits(float v) const { return units_a + (v - value_a) * (units_b - units_a) / (value_b - value_a); }
  float toValue(float u) const { return value_a + (u - units_a) * (value_b - value_a) / (units_b - units_a); }
};

// Slot i < map.joints is joint i, slot map.joints the gripper (servo_frame.h).
SlotLine slotLine(const ServoMap& map, int slot, OutputKind kind);
// The channel of a slot; -1 when the map has no such servo.
int slotChannel(const ServoMap& map, int slot);

}  // namespace wiiarm
