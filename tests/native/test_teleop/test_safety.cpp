// Target clamp, rumble edges, LED states, faults (timeout, disconnect),
// emergency hold, home interpolation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "rig.h"
#include "wiiarm/target_motion.h"

namespace wiiarm {
namespace {

using test::Rig;

void toMode(Rig& r, Mode m) {
  while (r.ctl.mode() != m) r.press(kBtnMinus);
}

float maxAbsDiff(const JointArray& a, const JointArray& b) {
  float m = 0.f;
  for (int i = 0; i < kMaxJoints; ++i) m = std::fmax(m, std::fabs(a[i] - b[i]));
  return m;
}

TEST(TargetClamp, HelperClampsOnlyBeyondTheDistance) {
  const float ee[3] = {1.f, 1.f, 1.f};
  float t[3] = {1.f, 1.f, 4.f};
  EXPECT_TRUE(clampTargetToReach(t, ee, 0.5f));
  EXPECT_NEAR(t[2], 1.5f, 1e-6f);
  EXPECT_EQ(t[0], 1.f);
  float u[3] = {1.2f, 1.f, 1.f};
  EXPECT_FALSE(clampTargetToReach(u, ee, 0.5f));
  EXPECT_EQ(u[0], 1.2f);
  EXPECT_FALSE(clampTargetToReach(t, ee, 0.f));  // 0: no clamp
}

TEST(TargetClamp, TargetNeverFartherThanMaxFromTheArmAndMayLeaveWorkspace) {
  Rig r(test::lynx());
  TeleopConfig c = r.ctl.config();
  c.linear_speed = 1.f;  // far faster than the arm can follow
  ASSERT_TRUE(r.ctl.configure(c, r.ctl.ikParams()));
  const float dmax = r.ctl.ikParams().max_target_distance;
  ASSERT_GT(dmax, 0.f);
  r.tick();
  bool clamped = false;
  r.in.buttons = kBtnUp;  // straight ahead, out of reach
  for (int k = 0; k < 400; ++k) {
    float ee_before[3];
    std::memcpy(ee_before, r.out->ee, sizeof ee_before);
    r.tick();
    EXPECT_LE(r.dist(r.out->target, ee_before), dmax + 1e-5f) << k;
    clamped |= (r.out->flags & kFlagTargetClamped) != 0;
  }
  EXPECT_TRUE(clamped);
  // Reach of the Lynx 6 from the shoulder is 0.388 m; the target is beyond.
  const float sh[3] = {0.f, 0.f, 0.05f};
  EXPECT_GT(r.dist(r.out->target, sh), 0.388f);
  EXPECT_GT(r.dist(r.out->target, r.out->ee), 0.5f * dmax);
}

int countPulses(Rig& r, int ticks, uint16_t expected_ms) {
  int n = 0;
  for (int i = 0; i < ticks; ++i) {
    r.tick();
    if (r.out->rumble_ms) {
      EXPECT_EQ(r.out->rumble_ms, expected_ms);
      ++n;
    }
  }
  return n;
}

TEST(Rumble, OncePerLimitEventInJointMode) {
  Rig r(test::lynx());
  r.tick(5);
  toMode(r, Mode::Joint);
  const int j = test::lynx().defaults.joint_mode[2];
  const float qmax = r.ctl.ikParams().limits.max[j];
  const uint16_t ms = r.ctl.config().rumble_ms;
  ASSERT_GT(ms, 0);
  r.in.buttons = kBtnUp;
  EXPECT_EQ(countPulses(r, 600, ms), 1);  // reaches the limit and stays there
  EXPECT_EQ(r.out->q[j], qmax);
  EXPECT_TRUE(r.out->limit_mask & (1u << j));
  EXPECT_TRUE(r.out->flags & kFlagAtLimit);
  // Leaving by less than the re-arm margin and coming back: no new pulse.
  r.in.buttons = kBtnDown;
  EXPECT_EQ(countPulses(r, 5, ms), 0);
  EXPECT_FALSE(r.out->limit_mask & (1u << j));
  r.in.buttons = kBtnUp;
  EXPECT_EQ(countPulses(r, 10, ms), 0);
  // Leaving properly and coming back: exactly one more.
  r.in.buttons = kBtnDown;
  EXPECT_EQ(countPulses(r, 30, ms), 0);
  r.in.buttons = kBtnUp;
  EXPECT_EQ(countPulses(r, 60, ms), 1);
}

TEST(Rumble, WristLimitPulsesOnce) {
  Rig r(test::lynx());
  r.tick(5);
  r.in.buttons = kBtnRight;
  EXPECT_EQ(countPulses(r, 400, r.ctl.config().rumble_ms), 1);
  EXPECT_EQ(r.out->q[4], r.ctl.ikParams().limits.max[4]);
}

TEST(Rumble, IkDrivenLimitPulsesOnce) {
  Rig r(test::lynx());
  r.tick(5);
  toMode(r, Mode::Spherical);
  r.tilt(0.f, 60.f);  // full azimuth to the left: the waist runs into +90 deg
  int pulses = countPulses(r, 800, r.ctl.config().rumble_ms);
  // The WDLS weights make the limit asymptotic: close, not necessarily on it.
  const float range = r.ctl.ikParams().limits.max[0] - r.ctl.ikParams().limits.min[0];
  EXPECT_NEAR(r.out->q[0], r.ctl.ikParams().limits.max[0], LimitWatch::kOnLimitFraction * range);
  EXPECT_TRUE(r.out->limit_mask & 1u);
  EXPECT_GE(pulses, 1);
  EXPECT_LE(pulses, 2);  // the waist, maybe one more joint: never every tick
  EXPECT_EQ(countPulses(r, 300, r.ctl.config().rumble_ms), 0);  // sitting there: quiet
}

TEST(Rumble, ZeroDisables) {
  Rig r(test::lynx());
  TeleopConfig c = r.ctl.config();
  c.rumble_ms = 0;
  ASSERT_TRUE(r.ctl.configure(c, r.ctl.ikParams()));
  r.in.buttons = kBtnRight;
  EXPECT_EQ(countPulses(r, 400, 0), 0);
}

TEST(Leds, PatternPerState) {
  Rig r(test::lynx());
  r.tick();
  EXPECT_EQ(r.out->leds, kLedsCartesian);
  r.press(kBtnMinus);
  EXPECT_EQ(r.out->leds, kLedsSpherical);
  r.press(kBtnMinus);
  EXPECT_EQ(r.out->leds, kLedsJoint);
  r.press(kBtnHome);
  EXPECT_EQ(r.out->leds, kLedsHold);
  r.press(kBtnHome);
  EXPECT_EQ(r.out->leds, kLedsJoint);
  r.in.buttons = kBtnUp;
  r.tick(50);  // away from home
  r.in.buttons = 0;
  r.press(kBtnPlus);
  ASSERT_TRUE(r.out->flags & kFlagHoming);
  EXPECT_EQ(r.out->leds, kLedsHoming);
  r.ctl.setHold(true);
  r.tick();
  EXPECT_EQ(r.out->leds, kLedsHold);  // hold wins and cancels homing
  EXPECT_FALSE(r.out->flags & kFlagHoming);
}

TEST(Faults, InputTimeoutHoldsAndResumesWithoutJump) {
  Rig r(test::lynx());
  r.tick(5);
  r.tilt(30.f, 0.f);
  r.tick(40);
  ASSERT_GT(r.out->tilt.pitch, 0.5f);
  // Reports stop (out of range) while the remote is still tilted.
  r.reporting = false;
  const uint32_t timeout = r.ctl.config().input_timeout_ms;
  r.tick(int(timeout / 10) + 1);
  ASSERT_TRUE(r.out->flags & kFlagInputLost);
  const JointArray q_hold = r.out->q;
  for (int k = 0; k < 100; ++k) {
    r.tick();
    EXPECT_EQ(r.out->q, q_hold);
    EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-6f);
    EXPECT_TRUE(r.out->flags & kFlagInputLost);
    EXPECT_EQ(r.out->rumble_ms, 0);
  }
  // Reports return, remote held at yet another angle: new rest pose, no jump.
  r.tilt(50.f, 10.f);
  r.reporting = true;
  r.tick();
  EXPECT_FALSE(r.out->flags & kFlagInputLost);
  EXPECT_EQ(r.out->tilt.pitch, 0.f);
  EXPECT_EQ(r.out->tilt.roll, 0.f);
  EXPECT_LT(maxAbsDiff(r.out->q, q_hold), 1e-4f);
  EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-4f);
  r.tick(20);
  EXPECT_LT(maxAbsDiff(r.out->q, q_hold), 1e-4f);  // still parked until the operator tilts
  r.tilt(80.f, 10.f);
  r.tick(30);
  EXPECT_GT(maxAbsDiff(r.out->q, q_hold), 1e-3f);  // and then it follows again
}

TEST(Faults, DisconnectStopsEverythingIncludingHoming) {
  Rig r(test::lynx());
  JointArray q0{0.5f, 1.0f, -1.0f, -2.0f, 0.5f, 0.f};
  r.ctl.resetPose(q0);
  r.tick();
  r.press(kBtnPlus);
  r.in.buttons = kBtnB;  // gripper closing too
  r.tick(5);
  ASSERT_TRUE(r.out->flags & kFlagHoming);
  r.in.connected = false;
  r.tick();
  const JointArray q_hold = r.out->q;
  const float g_hold = r.out->gripper;
  for (int k = 0; k < 100; ++k) {
    r.tick();
    EXPECT_EQ(r.out->q, q_hold);
    EXPECT_EQ(r.out->gripper, g_hold);
    EXPECT_TRUE(r.out->flags & kFlagDisconnected);
    EXPECT_FALSE(r.out->flags & kFlagHoming);
    EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-6f);
  }
  // Back, with B no longer held: nothing moves by itself.
  r.in.connected = true;
  r.in.buttons = 0;
  r.tick(50);
  EXPECT_FALSE(r.out->flags & (kFlagDisconnected | kFlagHoming));
  EXPECT_LT(maxAbsDiff(r.out->q, q_hold), 1e-4f);
  EXPECT_EQ(r.out->gripper, g_hold);
}

TEST(Faults, ButtonHeldAcrossReconnectIsNotAPress) {
  Rig r(test::lynx());
  r.tick();
  r.in.connected = false;
  r.tick(5);
  r.in.connected = true;
  r.in.buttons = kBtnMinus | kBtnHome;
  r.tick(5);
  EXPECT_EQ(r.out->mode, Mode::Cartesian);
  EXPECT_FALSE(r.out->flags & kFlagHold);
}

TEST(Faults, StartsDisconnectedAndFlagsMissingAccel) {
  Rig r(test::lynx());
  r.in.connected = false;
  r.tick();
  EXPECT_TRUE(r.out->flags & kFlagDisconnected);
  r.in.connected = true;
  r.in.accel_valid = false;  // connected without holding A
  r.tick();
  EXPECT_TRUE(r.out->flags & kFlagNoAccel);
  EXPECT_FALSE(r.out->tilt.valid);
  r.in.buttons = kBtnUp;  // buttons still work
  const float x0 = r.out->target[0];
  r.tick(5);
  EXPECT_GT(r.out->target[0], x0);
}

TEST(Hold, HomeButtonFreezesAllOutputsAndReleaseRecenters) {
  Rig r(test::lynx());
  r.tick(5);
  r.tilt(30.f, 0.f);
  r.tick(20);
  r.press(kBtnHome);
  ASSERT_TRUE(r.out->flags & kFlagHold);
  const TeleopOutput frozen = *r.out;
  r.tilt(-40.f, 40.f);
  r.in.buttons = kBtnUp | kBtnRight | kBtnB | kBtnTwo;
  for (int k = 0; k < 100; ++k) {
    r.tick();
    EXPECT_EQ(r.out->q, frozen.q);
    EXPECT_EQ(r.out->gripper, frozen.gripper);
    EXPECT_EQ(r.out->mode, frozen.mode);
    EXPECT_EQ(r.out->leds, kLedsHold);
    EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-6f);
  }
  r.in.buttons = 0;
  r.tick();
  r.press(kBtnMinus);  // ignored while held
  r.press(kBtnPlus);
  EXPECT_EQ(r.out->mode, frozen.mode);
  EXPECT_FALSE(r.out->flags & kFlagHoming);
  r.press(kBtnHome);  // release, remote still tilted
  EXPECT_FALSE(r.out->flags & kFlagHold);
  EXPECT_EQ(r.out->tilt.pitch, 0.f);
  EXPECT_LT(maxAbsDiff(r.out->q, frozen.q), 1e-4f);
  EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-4f);
}

TEST(Hold, ConsoleHoldNeedsConsoleRelease) {
  Rig r(test::lynx());
  r.tick();
  r.ctl.setHold(true);
  r.in.buttons = kBtnUp;
  r.tick();
  const JointArray q0 = r.out->q;
  r.tick(20);
  EXPECT_EQ(r.out->q, q0);
  EXPECT_TRUE(r.out->flags & kFlagHold);
  r.in.buttons = 0;
  r.press(kBtnHome);  // remote hold on as well
  r.press(kBtnHome);  // and off: the console still holds
  r.in.buttons = kBtnUp;
  r.tick(20);
  EXPECT_EQ(r.out->q, q0);
  r.ctl.setHold(false);
  r.tick(20);
  EXPECT_FALSE(r.out->flags & kFlagHold);
  EXPECT_NE(r.out->q, q0);
}

TEST(Home, InterpolatesBoundedArrivesTogetherNoJump) {
  Rig r(test::lynx());
  const JointArray q0{0.5f, 1.0f, -1.0f, -2.0f, 0.5f, 0.f};
  r.ctl.resetPose(q0);
  r.tick();
  JointArray home{};
  for (int i = 0; i < 5; ++i) home[i] = test::lynx().joint[i].home;
  const float dt = r.ctl.dt();
  float duration = 0.f;
  float vmax[5];
  for (int i = 0; i < 5; ++i) {
    vmax[i] = std::fmin(r.ctl.config().home_speed, r.ctl.ikParams().max_step[i] / dt);
    duration = std::fmax(duration, std::fabs(home[i] - q0[i]) / vmax[i]);
  }
  const int expected_ticks = int(std::ceil(duration / dt));

  r.in.buttons = kBtnPlus;
  JointArray prev = r.out->q;
  int ticks = 0;
  bool arrived = false;
  for (; ticks < 2000 && !arrived; ++ticks) {
    r.tick();
    r.in.buttons = 0;
    const JointArray& q = r.out->q;
    for (int i = 0; i < 5; ++i) EXPECT_LE(std::fabs(q[i] - prev[i]), vmax[i] * dt + 1e-5f) << "tick " << ticks;
    // Straight line in joint space: every joint at the same fraction.
    const float s0 = (q[3] - q0[3]) / (home[3] - q0[3]);
    for (int i = 0; i < 5; ++i)
      if (std::fabs(home[i] - q0[i]) > 1e-3f) {
        EXPECT_NEAR((q[i] - q0[i]) / (home[i] - q0[i]), s0, 1e-3f);
      }
    arrived = !(r.out->flags & kFlagHoming);
    prev = q;
  }
  EXPECT_TRUE(arrived);
  EXPECT_NEAR(ticks, expected_ticks, 2);
  for (int i = 0; i < 5; ++i) EXPECT_FLOAT_EQ(r.out->q[i], home[i]);
  EXPECT_LT(r.dist(r.out->target, r.out->ee), 1e-6f);
  r.tick(50);  // and stays there
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.out->q[i], home[i], 1e-4f);
}

TEST(Home, MotionPlusOrHoldCancels) {
  Rig r(test::lynx());
  const JointArray q0{0.5f, 1.0f, -1.0f, -2.0f, 0.5f, 0.f};
  r.ctl.resetPose(q0);
  r.tick();
  r.press(kBtnPlus);
  r.tick(10);
  ASSERT_TRUE(r.out->flags & kFlagHoming);
  r.in.buttons = kBtnA;  // gripper does not cancel
  r.tick(5);
  EXPECT_TRUE(r.out->flags & kFlagHoming);
  r.in.buttons = kBtnUp;  // motion does
  r.tick();
  EXPECT_FALSE(r.out->flags & kFlagHoming);
  r.in.buttons = 0;
  r.tick();

  r.press(kBtnPlus);
  r.tick(5);
  ASSERT_TRUE(r.out->flags & kFlagHoming);
  r.tilt(3.f, 0.f);  // inside the dead zone: not a motion input
  r.tick(20);
  EXPECT_TRUE(r.out->flags & kFlagHoming);
  r.tilt(30.f, 0.f);
  r.tick(20);
  EXPECT_FALSE(r.out->flags & kFlagHoming);
  r.tilt(0.f, 0.f);
  r.tick(20);

  r.press(kBtnPlus);
  r.tick(5);
  ASSERT_TRUE(r.out->flags & kFlagHoming);
  r.press(kBtnPlus);  // a second + cancels (and does not restart)
  EXPECT_FALSE(r.out->flags & kFlagHoming);
  const JointArray qc = r.out->q;
  r.tick(20);
  EXPECT_LT(maxAbsDiff(r.out->q, qc), 1e-3f);
}

TEST(Home, HomePoseOnALimitDoesNotRumble) {
  ArmDescriptor arm = test::lynx();
  arm.joint[2].home = arm.joint[2].max;  // elbow homes onto its limit
  Rig r(arm);
  r.ctl.resetPose(JointArray{0.5f, 1.0f, -1.0f, -2.0f, 0.5f, 0.f});
  r.tick();
  r.press(kBtnPlus);
  int pulses = 0;
  for (int k = 0; k < 1000; ++k) pulses += r.tick().rumble_ms ? 1 : 0;
  ASSERT_FALSE(r.out->flags & kFlagHoming);
  EXPECT_EQ(r.out->q[2], arm.joint[2].max);
  EXPECT_EQ(pulses, 0);
}

TEST(Home, MotionButtonAlreadyHeldCancelsToo) {
  Rig r(test::lynx());
  const JointArray q0{0.5f, 1.0f, -1.0f, -2.0f, 0.5f, 0.f};
  r.ctl.resetPose(q0);
  r.tick();
  r.in.buttons = kBtnLeft;  // wrist turning
  r.tick(3);
  r.in.buttons = kBtnLeft | kBtnPlus;  // + pressed with the d-pad still held
  r.tick();
  r.in.buttons = kBtnLeft;
  r.tick(2);
  EXPECT_FALSE(r.out->flags & kFlagHoming);  // the operator is driving: no home run
}

TEST(Config, BadValuesAreRefusedOrSanitized) {
  Rig r(test::lynx());
  r.tick();
  TeleopConfig c = r.ctl.config();
  c.linear_speed = NAN;
  c.control_hz = 0;
  c.tilt_full_deg = 1.f;  // below the dead zone
  IkParams p = r.ctl.ikParams();
  p.lambda = NAN;
  EXPECT_FALSE(r.ctl.configure(c, p));
  EXPECT_TRUE(std::isfinite(r.ctl.config().linear_speed));
  EXPECT_GT(r.ctl.config().control_hz, 0);
  EXPECT_GT(r.ctl.config().tilt_full_deg, r.ctl.config().tilt_deadzone_deg);
  EXPECT_EQ(r.ctl.ikParams().lambda, test::lynx().defaults.lambda);
  p = r.ctl.ikParams();
  p.limits.min[0] = 1.f;
  p.limits.max[0] = -1.f;
  EXPECT_FALSE(r.ctl.configure(r.ctl.config(), p));
  r.in.buttons = kBtnUp;
  r.tick(50);
  for (float v : r.out->q) EXPECT_TRUE(std::isfinite(v));
}

TEST(ResetPose, NonFiniteAndOutOfRangeAreRepaired) {
  Rig r(test::lynx());
  JointArray q{NAN, 100.f, -100.f, INFINITY, 0.5f, 0.f};
  r.ctl.resetPose(q);
  const TeleopOutput& o = r.ctl.output();
  EXPECT_EQ(o.q[0], test::lynx().joint[0].home);
  EXPECT_EQ(o.q[1], r.ctl.ikParams().limits.max[1]);
  EXPECT_EQ(o.q[2], r.ctl.ikParams().limits.min[2]);
  EXPECT_EQ(o.q[3], test::lynx().joint[3].home);
  EXPECT_LT(r.dist(o.target, o.ee), 1e-6f);
}

}  // namespace
}  // namespace wiiarm
