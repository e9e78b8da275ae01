// Test rig: one arm, its solver, the controller, and a scripted remote that
// reports every tick at the control rate (as accel mode does).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "../test_input/input_rig.h"  // tiltCounts
#include "wiiarm/arm_model.h"
#include "wiiarm/generated/all_arms.h"
#include "wiiarm/silence_rule.h"
#include "wiiarm/teleop_controller.h"

namespace wiiarm {
namespace test {


struct Rig {
  explicit Rig(const ArmDescriptor& a) : arm(a), solver(a), ctl(a, solver.engine()) {
    in.connected = true;
    in.device = InputDevice::kWiiRemote;
    in.accel_valid = true;
    tiltCounts(0.f, 0.f, in.accel);
  }

  // n ticks of 10 ms with a fresh report each (unless reporting == false).
  const TeleopOutput& tick(int n = 1) {
    for (int i = 0; i < n; ++i) {
      now += 10;
      if (reporting) {
        in.last_report_ms = now;
        in.fresh = true;
      } else {
        in.fresh = false;
      }
      out = &ctl.tick(in, link());
    }
    return *out;
  }
  // The link the application gives the controller: the governor's silence rule.
  LinkState link() const { return inputLink(in, now, ctl.config().input_timeout_ms); }
  void tilt(float pitch_deg, float roll_deg) { tiltCounts(pitch_deg, roll_deg, in.accel); }
  // Press and release a button (two ticks).
  void press(uint16_t b) {
    in.buttons |= b;
    tick();
    in.buttons &= uint16_t(~b);
    tick();
  }
  float dist(const float a[3], const float b[3]) const {
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
  }

  const ArmDescriptor& arm;
  ArmSolver solver;
  TeleopController ctl;
  InputSample in{};
  uint32_t now = 1000;
  bool reporting = true;
  const TeleopOutput* out = &ctl.output();
};

inline const ArmDescriptor& lynx() { return kArmLynx6; }

}  // namespace test
}  // namespace wiiarm
