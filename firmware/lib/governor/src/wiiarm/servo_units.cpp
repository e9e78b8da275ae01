#include "wiiarm/servo_units.h"

#include <cmath>

namespace wiiarm {

SlotLine slotLine(const ServoMap& map, int slot, OutputKind kind) {
  const bool raw = outputEncoder(kind).raw;
  SlotLine l;
  if (slot >= 0 && slot < map.joints && slot < kMaxJoints) {
    const ServoCalibration& c = map.joint[slot];
    l.value_a = c.q_a;
    l.value_b = c.q_b;
    l.units_a = raw ? float(c.raw_a) : float(c.us_a);
    l.units_b = raw ? float(c.raw_b) : float(c.us_b);
  } else if (slot == map.joints && map.gripper.present) {
    const GripperSpec& g = map.gripper;
    l.value_a = 0.f;
    l.value_b = 1.f;
    l.units_a = raw ? float(g.raw_open) : float(g.us_open);
    l.units_b = raw ? float(g.raw_closed) : float(g.us_closed);
  } else {
    return l;
  }
  l.ok = std::isfinite(l.value_a) && std::isfinite(l.value_b) && l.value_a != l.value_b && l.units_a != l.units_b;
  return l;
}

int slotChannel(const ServoMap& map, int slot) {
  if (slot >= 0 && slot < map.joints && slot < kMaxJoints) return map.joint[slot].channel;
  if (slot == map.joints && map.gripper.present) return map.gripper.channel;
  return -1;
}

}  // namespace wiiarm
