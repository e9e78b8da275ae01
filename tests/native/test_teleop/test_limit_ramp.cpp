// Limits narrowed past the pose (`set j0.max -1.0` with the waist at 0, a
// `load` or `restore` with narrower limits) bring q into them at each
// joint's speed -- in every mode, while homing and while the remote is
// gone -- never in one tick; an emergency hold freezes the ramp too. And the
// input-loss hold: never off for a remote that reports continuously, the
// link state alone for one that reports only on button changes.
#include <gtest/gtest.h>

#include <cmath>

#include "rig.h"

namespace wiiarm {
namespace {

using test::Rig;

void toMode(Rig& r, Mode m) {
  while (r.ctl.mode() != m) r.press(kBtnMinus);
}

// Narrows joint j's limit `max` (or min) to v; q stays where it is now.
void narrow(Rig& r, int j, bool max, float v) {
  IkParams p = r.ctl.ikParams();
  (max ? p.limits.max : p.limits.min)[j] = v;
  const JointArray before = r.ctl.output().q;
  ASSERT_TRUE(r.ctl.configure(r.ctl.config(), p));
  ASSERT_EQ(r.ctl.output().q, before) << "configure itself moves nothing";
}

// Ticks until joint j is within v (max side: <= v), checking every tick that
// no joint moves faster than its max_step; -1 if it never arrives.
int ticksToReach(Rig& r, int j, bool max, float v, int limit = 2000) {
  const IkParams& p = r.ctl.ikParams();
  JointArray prev = r.ctl.output().q;
  for (int t = 1; t <= limit; ++t) {
    r.tick();
    const JointArray& q = r.out->q;
    for (int i = 0; i < r.arm.joints; ++i)
      EXPECT_LE(std::fabs(q[i] - prev[i]), p.max_step[i] * 1.0001f + 1e-6f) << "joint " << i << " tick " << t;
    prev = q;
    if (max ? q[j] <= v : q[j] >= v) return t;
  }
  return -1;
}

TEST(LimitRamp, NarrowedMaxBringsTheWaistInAtItsSpeed) {
  Rig r(test::lynx());
  r.tick(3);
  ASSERT_EQ(r.out->q[0], 0.f);
  narrow(r, 0, true, -1.0f);
  r.tick();
  EXPECT_TRUE(r.out->flags & kFlagRamping);
  EXPECT_LT(r.out->q[0], 0.f);
  EXPECT_GT(r.out->q[0], -0.02f) << "one step, not the whole way";
  const int t = ticksToReach(r, 0, true, -1.0f);
  const float step = r.ctl.ikParams().max_step[0];
  EXPECT_NEAR(t, 1.0f / step - 1.f, 2.f);
  r.tick();
  EXPECT_FALSE(r.out->flags & kFlagRamping);
  EXPECT_LE(r.out->q[0], -1.0f);
  EXPECT_EQ(r.ctl.limitsInForce().max[0], -1.0f);
  EXPECT_LT(r.dist(r.out->target, r.out->ee), r.ctl.ikParams().max_target_distance + 1e-4f);
}

TEST(LimitRamp, NarrowedMinWhileDrivingInEveryMode) {
  for (Mode m : {Mode::Cartesian, Mode::Spherical, Mode::Joint}) {
    SCOPED_TRACE(modeName(m));
    Rig r(test::lynx());
    r.tick();
    toMode(r, m);
    r.tilt(20.f, 15.f);  // the operator keeps driving throughout
    r.tick(20);
    const float q1 = r.out->q[1];
    narrow(r, 1, false, q1 + 0.4f);
    const int t = ticksToReach(r, 1, false, q1 + 0.4f);
    ASSERT_GT(t, 0);
    EXPECT_GE(t, int(0.4f / r.ctl.ikParams().max_step[1]) - 2);
    r.tick(50);
    EXPECT_GE(r.out->q[1], q1 + 0.4f - 1e-6f) << "and it stays inside";
    EXPECT_FALSE(r.out->flags & kFlagRamping);
    for (float v : r.out->q) EXPECT_TRUE(std::isfinite(v));
  }
}

TEST(LimitRamp, WhileHomingTheRampAndTheHomeRunShareTheSpeed) {
  Rig r(test::lynx());
  const JointArray q0{-0.5f, 1.0f, -1.0f, -2.0f, 0.5f, 0.f};
  r.ctl.resetPose(q0);
  r.tick();
  r.press(kBtnPlus);
  ASSERT_TRUE(r.out->flags & kFlagHoming);
  narrow(r, 0, false, 0.5f);  // home (0) is now outside: home becomes 0.5
  EXPECT_GT(ticksToReach(r, 0, false, 0.5f), 0);
  r.tick(400);
  EXPECT_NEAR(r.out->q[0], 0.5f, 1e-5f);
  EXPECT_FALSE(r.out->flags & (kFlagHoming | kFlagRamping));
}

TEST(LimitRamp, EmergencyHoldFreezesTheRampUntilReleased) {
  Rig r(test::lynx());
  r.tick();
  r.ctl.setHold(true);
  r.tick();
  narrow(r, 0, true, -1.0f);
  for (int k = 0; k < 50; ++k) {
    r.tick();
    ASSERT_EQ(r.out->q[0], 0.f);
    ASSERT_TRUE(r.out->flags & kFlagRamping) << "pending, and shown";
  }
  r.ctl.setHold(false);
  EXPECT_GT(ticksToReach(r, 0, true, -1.0f), 50);
}

TEST(LimitRamp, RunsWhileTheRemoteIsGone) {
  Rig r(test::lynx());
  r.tick();
  r.in.connected = false;
  r.tick();
  narrow(r, 0, true, -0.5f);
  EXPECT_GT(ticksToReach(r, 0, true, -0.5f), 20);
  EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-6f) << "the resting target follows the arm";
}

TEST(LimitRamp, WideningIsImmediateAndMovesNothing) {
  Rig r(test::lynx());
  r.tick();
  narrow(r, 0, true, -0.3f);
  ticksToReach(r, 0, true, -0.3f);
  const JointArray q = r.out->q;
  IkParams p = r.ctl.ikParams();
  p.limits.max[0] = 1.0f;
  ASSERT_TRUE(r.ctl.configure(r.ctl.config(), p));
  r.tick();
  EXPECT_EQ(r.ctl.limitsInForce().max[0], 1.0f);
  EXPECT_FALSE(r.out->flags & kFlagRamping);
  EXPECT_EQ(r.out->q, q);
}

TEST(LimitRamp, ConfigureEveryTickDoesNotRestartOrStallTheRamp) {
  // A tuning flood (one `set` per tick) during a ramp.
  Rig r(test::lynx());
  r.tick();
  narrow(r, 0, true, -1.0f);
  int t = 0;
  for (; t < 2000 && r.out->q[0] > -1.0f; ++t) {
    IkParams p = r.ctl.ikParams();
    p.lambda = t % 2 ? 0.05f : 0.051f;
    ASSERT_TRUE(r.ctl.configure(r.ctl.config(), p));
    r.tick();
  }
  EXPECT_NEAR(t, 1.0f / r.ctl.ikParams().max_step[0], 2.f);
}

TEST(LimitRamp, ResetPoseIsANewPoseNotARamp) {
  Rig r(test::lynx());
  narrow(r, 0, true, -1.0f);
  r.ctl.resetPose(r.ctl.output().q);
  EXPECT_EQ(r.ctl.output().q[0], -1.0f);
  r.tick();
  EXPECT_FALSE(r.out->flags & kFlagRamping);
}

TEST(InputLoss, TimeoutZeroNoLongerTurnsItOff) {
  Rig r(test::lynx());
  TeleopConfig c = r.ctl.config();
  c.input_timeout_ms = 0;
  ASSERT_TRUE(r.ctl.configure(c, r.ctl.ikParams()));
  EXPECT_GE(r.ctl.config().input_timeout_ms, kMinInputTimeoutMs);
  r.tick(5);
  r.tilt(30.f, 0.f);
  r.tick(30);
  r.reporting = false;  // accelerometer remote out of range
  r.tick(40);
  EXPECT_TRUE(r.out->flags & kFlagInputLost);
  const JointArray q = r.out->q;
  r.tick(100);
  EXPECT_EQ(r.out->q, q) << "the arm holds";
}

TEST(InputLoss, ButtonOnlyRemoteHoldingAButtonKeepsMoving) {
  // Without the accelerometer the remote reports only on changes: holding
  // d-pad up for 3 s sends one report. That is not an input loss.
  Rig r(test::lynx());
  r.in.accel_valid = false;
  r.tick(3);
  r.in.buttons = kBtnUp;
  r.tick();
  r.reporting = false;
  const float x0 = r.out->target[0];
  for (int k = 0; k < 300; ++k) {
    r.tick();
    ASSERT_FALSE(r.out->flags & kFlagInputLost) << "tick " << k;
  }
  EXPECT_GT(r.out->target[0], x0 + 0.1f);
  r.in.connected = false;  // what stops it: the link
  r.tick();
  EXPECT_TRUE(r.out->flags & kFlagDisconnected);
}

}  // namespace
}  // namespace wiiarm
