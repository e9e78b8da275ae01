// Rising-edge detector for "a joint reached its limit", used for the rumble
// pulse: fires once per event; the joint must first leave the limit by a
// margin (hysteresis) before it can fire again, so a solver that dithers on
// the limit by a few microradians does not buzz the remote every tick.
#pragma once

#include <cstdint>

#include "wiiarm/ik_engine.h"

namespace wiiarm {

class LimitWatch {
 public:
  // "On a limit": within this fraction of the joint's range of it. Not exact
  // equality, because the WDLS weights make limits asymptotic -- an IK-driven
  // joint creeps toward its limit and may never sit exactly on it.
  static constexpr float kOnLimitFraction = 0.005f;  // 0.9 deg of a 180 deg joint
  // Leaving the limit means moving this fraction of the range away.
  static constexpr float kRearmFraction = 0.02f;

  static bool onLimit(float q, float qmin, float qmax);
  // Joints of q that sit on a limit (bit i), unlimited joints never.
  static uint8_t atLimitMask(const JointArray& q, const JointLimits& lim, int joints);

  // Forget the history: joints on a limit now count as already reported,
  // every other limited joint may fire.
  void reset(const JointArray& q, const JointLimits& lim, int joints);
  // One tick; returns the joints that newly reached a limit. With
  // report == false the state still advances but nothing is returned
  // (homing, hold: the operator is not driving).
  uint8_t update(const JointArray& q, const JointLimits& lim, int joints, bool report = true);

  // The whole state (teleop_snapshot.h).
  uint8_t armed() const { return armed_; }
  void setArmed(uint8_t mask) { armed_ = mask; }

 private:
  uint8_t armed_ = 0;  // bit i: joint i is away from its limits, may fire
};

}  // namespace wiiarm
