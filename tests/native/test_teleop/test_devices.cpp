// The teleop core driven by the other input devices: a gamepad and a Wii
// Remote with a Nunchuk move the same target the same way, a Nunchuk
// plugged in or out mid-motion neither stops the session nor moves the arm,
// a held stick that falls silent stops like a lost remote, and a drifting
// pad leaves the arm alone.
#include <gtest/gtest.h>

#include <cmath>

#include "rig.h"

namespace wiiarm {
namespace {

using test::axisAt;
using test::Rig;

Rig& asGamepad(Rig& r) {
  r.in.device = InputDevice::kGamepad;
  r.in.accel_valid = false;
  r.in.accel[0] = r.in.accel[1] = r.in.accel[2] = 0;
  return r;
}

float largestStep(const Rig& r) {
  float m = 0.f;
  for (int i = 0; i < 5; ++i) m = std::fmax(m, r.ctl.ikParams().max_step[i]);
  return m;
}

float maxJointStep(const JointArray& a, const JointArray& b, int n) {
  float m = 0.f;
  for (int i = 0; i < n; ++i) m = std::fmax(m, std::fabs(a[i] - b[i]));
  return m;
}

TEST(Gamepad, SticksMoveTheTargetAndStopWhenReleased) {
  Rig r(test::lynx());
  asGamepad(r).tick(5);
  const float x0 = r.out->ee[0], z0 = r.out->ee[2];
  r.in.axes[kAxisLY] = axisAt(1.f);  // left stick up: forward
  r.tick(100);
  EXPECT_NEAR(r.out->target[0] - x0, r.ctl.config().linear_speed * 1.0f, 0.01f);
  EXPECT_GT(r.out->ee[0] - x0, 0.03f);
  r.in.axes[kAxisLY] = 0;
  r.tick(50);  // let the arm catch up with the target
  const JointArray parked = r.out->q;
  r.tick(100);
  EXPECT_LT(maxJointStep(parked, r.out->q, 5), 1e-4f) << "released: the arm stays";
  r.in.axes[kAxisRY] = axisAt(1.f);  // right stick up: z
  r.tick(60);
  EXPECT_GT(r.out->ee[2] - z0, 0.02f);
  EXPECT_EQ(r.out->flags & (kFlagNoAccel | kFlagInputLost | kFlagDisconnected), 0);
}

TEST(Gamepad, TriggersDriveTheGripperAndButtonsTheActions) {
  Rig r(test::lynx());
  asGamepad(r).tick(2);
  r.in.axes[kAxisR2] = axisAt(1.f);
  r.tick(50);
  EXPECT_NEAR(r.out->gripper, r.ctl.config().gripper_speed * 0.5f, 0.02f);
  r.in.axes[kAxisR2] = 0;
  r.press(kPadSelect);
  EXPECT_EQ(r.ctl.mode(), Mode::Spherical);
  r.press(kPadSystem);
  EXPECT_TRUE(r.ctl.held());
  EXPECT_EQ(r.out->leds, kLedsHold);
  r.press(kPadSystem);
  EXPECT_FALSE(r.ctl.held());
  r.in.axes[kAxisLY] = axisAt(1.f);  // away from home first
  r.tick(100);
  r.in.axes[kAxisLY] = 0;
  r.press(kPadStart);
  EXPECT_TRUE(r.ctl.homing());
  r.in.axes[kAxisL2] = axisAt(1.f);  // the gripper works while going home
  r.tick();
  EXPECT_TRUE(r.ctl.homing());
  r.in.axes[kAxisLX] = axisAt(0.5f);  // a stick takes over
  r.tick();
  EXPECT_FALSE(r.ctl.homing());
}

TEST(Gamepad, HeldStickThatFallsSilentStopsTheArmAndResumesWithoutAJump) {
  Rig r(test::lynx());
  asGamepad(r).tick(2);
  r.in.axes[kAxisLX] = axisAt(-1.f);  // left: waist turns
  r.tick(40);
  r.reporting = false;  // out of range with the stick still pushed
  r.tick(30);           // 300 ms: the limit
  EXPECT_EQ(r.out->flags & kFlagInputLost, 0);
  r.tick();
  EXPECT_NE(r.out->flags & kFlagInputLost, 0);
  const JointArray stopped = r.out->q;
  r.tick(100);
  EXPECT_EQ(r.out->q, stopped);
  r.reporting = true;  // back, stick still pushed: resumes from where it is
  const JointArray before = r.out->q;
  r.tick();
  EXPECT_LE(maxJointStep(before, r.out->q, 5), largestStep(r) * 1.001f);
}

TEST(Gamepad, DriftingSticksLeaveTheArmAlone) {
  Rig r(test::lynx());
  asGamepad(r).tick(2);
  const JointArray q0 = r.out->q;
  for (int i = 0; i < 500; ++i) {
    const float w = 0.13f * std::sin(0.21f * float(i));
    for (int a = 0; a < kInputAxes; ++a) r.in.axes[a] = axisAt(a >= kAxisL2 ? std::fabs(w) * 0.3f : w);
    r.tick();
  }
  EXPECT_EQ(r.out->q, q0);
  EXPECT_EQ(r.out->gripper, 0.f);
}

TEST(Nunchuk, StickAndCZMoveTheTarget) {
  Rig r(test::lynx());
  r.in.device = InputDevice::kWiiNunchuk;
  r.tick(5);
  const float y0 = r.out->target[1], z0 = r.out->target[2];
  r.in.axes[kAxisLX] = axisAt(-0.7f);  // stick left: y left
  r.tick(50);
  EXPECT_GT(r.out->target[1] - y0, 0.02f);
  r.in.axes[kAxisLX] = 0;
  r.in.buttons = kBtnC;
  r.tick(50);
  EXPECT_GT(r.out->target[2] - z0, 0.02f);
}

TEST(Nunchuk, PluggedInAndOutMidMotionNeitherStopsNorJumps) {
  Rig r(test::lynx());
  r.tick(5);
  r.in.buttons = kBtnUp;  // driving forward on the remote alone
  r.tilt(25.f, 0.f);      // and up
  r.tick(60);
  const float max_step = largestStep(r);
  for (int plug = 0; plug < 6; ++plug) {
    const JointArray before = r.out->q;
    r.in.device = plug % 2 == 0 ? InputDevice::kWiiNunchuk : InputDevice::kWiiRemote;
    if (r.in.device == InputDevice::kWiiNunchuk) r.in.axes[kAxisLY] = axisAt(0.8f);  // stick already pushed
    else r.in.axes[kAxisLY] = 0;
    r.tick();
    // The change tick: no fault, target onto the arm, nothing moves beyond
    // what one solver step toward that target does (none: it is the arm).
    EXPECT_EQ(r.out->flags & (kFlagInputLost | kFlagDisconnected | kFlagHold), 0);
    EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-6f);
    EXPECT_LT(maxJointStep(before, r.out->q, 5), 1e-5f);
    // Afterwards the new device drives at once, within the joints' speeds.
    JointArray prev = r.out->q;
    for (int k = 0; k < 30; ++k) {
      r.tick();
      EXPECT_LE(maxJointStep(prev, r.out->q, 5), max_step * 1.001f);
      prev = r.out->q;
    }
    EXPECT_GT(maxJointStep(before, r.out->q, 5), 1e-3f) << "the session goes on after plug " << plug;
  }
}

TEST(Devices, ADeviceFlappingEveryTickNeitherMovesNorActs) {
  // A loose Nunchuk plug, or a link layer gone mad: the device changes on
  // every tick with everything held. Every tick is a still tick.
  Rig r(test::lynx());
  r.tick(5);
  r.tilt(40.f, 30.f);
  r.in.buttons = kBtnUp | kBtnMinus | kBtnPlus | kBtnTwo | kBtnC;
  for (auto& a : r.in.axes) a = axisAt(1.f);
  const InputDevice devs[] = {InputDevice::kWiiNunchuk, InputDevice::kWiiRemote, InputDevice::kGamepad};
  const JointArray q0 = r.out->q;
  const Mode m0 = r.ctl.mode();
  for (int k = 0; k < 300; ++k) {
    r.in.device = devs[k % 3];
    r.tick();
    EXPECT_EQ(r.out->q, q0) << k;
    EXPECT_EQ(r.out->flags & (kFlagInputLost | kFlagDisconnected), 0) << k;
  }
  EXPECT_EQ(r.ctl.mode(), m0);
  EXPECT_FALSE(r.ctl.homing());
  EXPECT_FALSE(r.ctl.orientationOn());
  EXPECT_EQ(r.out->gripper, 0.f);
}

}  // namespace
}  // namespace wiiarm
