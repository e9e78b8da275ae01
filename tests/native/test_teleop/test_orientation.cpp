// Orientation hold in teleoperation (tool_axis_hold.h, the pose task): what
// each arm can hold, the toggle and its LEDs, the measured hold while the
// target moves 10 cm, turning the held axis, and the safety rules of the
// position task (limits, steps, holds, input loss) with the pose task on.
#include <gtest/gtest.h>

#include <cmath>

#include "rig.h"
#include "wiiarm/generated/all_arms.h"

namespace wiiarm {
namespace {

using test::axisAt;
using test::Rig;

constexpr float kRadToDeg = 57.2957795f;

float angleDeg(const float a[3], const float b[3]) { return angleBetween(a, b) * kRadToDeg; }

void toolAxisOf(Rig& r, float out[3]) {
  Frame tool;
  r.solver.engine().forwardFrames(r.out->q, tool);
  for (int i = 0; i < 3; ++i) out[i] = tool.R[i][2];
}

float maxStep(const Rig& r) {
  float m = 0.f;
  for (int i = 0; i < r.arm.joints; ++i) m = std::fmax(m, r.ctl.ikParams().max_step[i]);
  return m;
}

TEST(OrientationHold, WhatEachArmCanHold) {
  Rig lynx(kArmLynx6), wp(kArmWorkpartner), kesla(kArmKesla2024);
  EXPECT_EQ(lynx.ctl.orientationKind(), AxisHoldKind::kApproach);
  EXPECT_EQ(wp.ctl.orientationKind(), AxisHoldKind::kApproach);  // 4 IK joints: the approach angle
  EXPECT_EQ(kesla.ctl.orientationKind(), AxisHoldKind::kNone);   // no wrist
}

TEST(OrientationHold, TwoTogglesItAndTheLedsShowIt) {
  Rig r(test::lynx());
  r.tick(5);
  r.press(kBtnTwo);
  EXPECT_TRUE(r.ctl.orientationActive());
  EXPECT_EQ(r.out->leds, kLedsCartesianOrient);
  EXPECT_NE(r.out->flags & kFlagOrientHold, 0);
  r.press(kBtnMinus);  // spherical: still held
  EXPECT_EQ(r.out->leds, kLedsSphericalOrient);
  r.press(kBtnMinus);  // joint mode: the joints are driven directly
  EXPECT_FALSE(r.ctl.orientationActive());
  EXPECT_EQ(r.out->leds, kLedsJoint);
  r.press(kBtnTwo);  // here 2 drives joint_mode[3], it does not toggle
  EXPECT_TRUE(r.ctl.orientationOn());
  r.press(kBtnMinus);  // back in Cartesian: held again, from the pose the joints left
  EXPECT_TRUE(r.ctl.orientationActive());
  float z[3];
  toolAxisOf(r, z);
  EXPECT_LT(angleDeg(z, r.out->axis_goal), 0.01f);
  r.press(kBtnTwo);
  EXPECT_FALSE(r.ctl.orientationOn());
  EXPECT_EQ(r.out->leds, kLedsCartesian);
  EXPECT_EQ(r.out->flags & kFlagOrientHold, 0);
}

TEST(OrientationHold, TheKeslaHasNoWristSoTheToggleDoesNothing) {
  Rig r(kArmKesla2024);
  r.tick(5);
  r.press(kBtnTwo);
  EXPECT_FALSE(r.ctl.orientationOn());
  EXPECT_EQ(r.out->leds, kLedsCartesian);
  r.ctl.setOrientationHold(true);
  EXPECT_FALSE(r.ctl.orientationActive());
}

// Drives the target with the remote for `ticks`, orientation hold on or off,
// and returns the largest angle between the tool axis and the one at the
// start (approach: false) or between the approach angles (approach: true).
struct Move {
  uint32_t buttons;
  float pitch, roll;
};
float worstDrift(const ArmDescriptor& arm, const Move& m, int ticks, bool hold, bool approach, float* moved) {
  Rig r(arm);
  r.tick(5);
  if (hold) r.press(kBtnTwo);
  float z0[3], p0[3];
  toolAxisOf(r, z0);
  for (int i = 0; i < 3; ++i) p0[i] = r.out->ee[i];
  const float az0 = std::atan2(r.out->ee[1], r.out->ee[0] - axisHoldGeometry(arm, r.solver.engine(), 0xF).yaw_origin[0]);
  const float beta0 = approachOf(z0, az0);
  r.in.buttons = m.buttons;
  r.tilt(m.pitch, m.roll);
  float worst = 0.f;
  for (int k = 0; k < ticks + 100; ++k) {
    if (k == ticks) {  // stop and let the arm settle on the target
      r.in.buttons = 0;
      r.tilt(0.f, 0.f);
      r.in.accel[0] = r.in.accel[1] = 0;
    }
    r.tick();
    float z[3];
    toolAxisOf(r, z);
    float d;
    if (approach) {
      const float az = std::atan2(r.out->ee[1], r.out->ee[0] - axisHoldGeometry(arm, r.solver.engine(), 0xF).yaw_origin[0]);
      d = std::fabs(approachOf(z, az) - beta0) * kRadToDeg;
    } else {
      d = angleDeg(z, z0);
    }
    worst = std::fmax(worst, d);
  }
  *moved = r.dist(r.out->ee, p0);
  return worst;
}

TEST(OrientationHold, ATenCentimetreMoveKeepsTheAxisWithinTwoDegrees) {
  struct Case {
    const ArmDescriptor* arm;
    const char* what;
    Move move;
    bool approach;  // across the arm's plane the waist turns: its approach angle is what stays
    bool drifts;    // without the hold the axis drifts more than 4 deg (in the arm's plane)
  };
  // Lynx 6: 0.05 m/s; Workpartner: 0.1 m/s. Full tilt (35 deg) is full speed.
  const Case cases[] = {
      {&kArmLynx6, "lynx6 back", {kBtnDown, 0.f, 0.f}, false, true},
      {&kArmLynx6, "lynx6 down", {0, -40.f, 0.f}, false, true},
      {&kArmLynx6, "lynx6 left", {0, 0.f, 40.f}, true, false},
      {&kArmWorkpartner, "workpartner forward", {kBtnUp, 0.f, 0.f}, false, true},
      {&kArmWorkpartner, "workpartner up", {0, 40.f, 0.f}, false, true},
      {&kArmWorkpartner, "workpartner left", {0, 0.f, 40.f}, true, false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Rig probe(*c.arm);
    const int ticks = int(std::lround(0.10f / probe.ctl.config().linear_speed / probe.ctl.dt()));
    float moved = 0.f;
    const float held = worstDrift(*c.arm, c.move, ticks, true, c.approach, &moved);
    EXPECT_GT(moved, 0.095f) << "the tip travelled 10 cm";
    EXPECT_LT(held, 2.f) << "orientation hold: worst axis drift, deg";
    // Without the hold the position task lets the wrist wander: the test
    // measures something.
    float moved_free = 0.f;
    const float free = worstDrift(*c.arm, c.move, ticks, false, c.approach, &moved_free);
    if (c.drifts) {
      EXPECT_GT(free, 4.f) << "without orientation hold, deg";
    }
    std::printf("[ measured ] %-20s hold %.3f deg, without %.1f deg, tip %.1f mm\n", c.what, held, free,
                moved * 1000.f);
  }
}

TEST(OrientationHold, AimingTurnsTheApproachAngleAndItStaysThere) {
  Rig r(test::lynx());
  r.tick(5);
  r.press(kBtnTwo);
  float z0[3];
  toolAxisOf(r, z0);
  const float beta0 = approachOf(z0, 0.f);
  r.in.buttons = kBtnOne;  // aim: hold 1 and tilt
  r.tick();
  r.tilt(-40.f, 0.f);      // nose down: tool tip down
  r.tick(25);
  r.in.buttons = 0;       // released while still tilted: that is the new neutral,
  r.tick(100);             // nothing more moves
  float z[3];
  toolAxisOf(r, z);
  const float turned = (approachOf(z, 0.f) - beta0) * kRadToDeg;
  EXPECT_LT(turned, -8.f) << "the tool pitched down";
  EXPECT_LT(angleDeg(z, r.out->axis_goal), 1.f) << "and is held there";
  EXPECT_LT(r.dist(r.out->ee, r.out->target), 0.002f);
}

TEST(OrientationHold, GamepadDpadPitchesTheToolAtTheWristSpeed) {
  Rig r(test::lynx());
  r.in.device = InputDevice::kGamepad;
  r.in.accel_valid = false;
  r.tick(5);
  r.press(kPadEast);
  ASSERT_TRUE(r.ctl.orientationActive());
  const float beta0 = approachOf(r.out->axis_goal, 0.f);
  r.in.buttons = kPadDown;
  r.tick(20);
  const float want = -r.ctl.config().wrist_speed * r.ctl.dt() * 20.f;
  EXPECT_NEAR(approachOf(r.out->axis_goal, 0.f) - beta0, want, 0.01f);
  r.in.buttons = kPadLeft;  // yaw: the Lynx's waist sets it, the wrist cannot
  const float before = std::atan2(r.out->axis_goal[1], r.out->axis_goal[0]);
  r.tick(20);
  EXPECT_NEAR(std::atan2(r.out->axis_goal[1], r.out->axis_goal[0]), before, 1e-4f);
}

TEST(OrientationHold, AnUnreachableAxisNeverRunsAheadAndTurnsBackAtOnce) {
  Rig r(test::lynx());
  r.in.device = InputDevice::kGamepad;
  r.in.accel_valid = false;
  r.tick(5);
  r.press(kPadEast);
  r.in.buttons = kPadUp;  // pitch up, far beyond what the wrist allows
  for (int k = 0; k < 1500; ++k) {
    r.tick();
    float z[3];
    toolAxisOf(r, z);
    ASSERT_LE(angleDeg(z, r.out->axis_goal), kMaxLead * kRadToDeg + 1.f) << "tick " << k;
    for (int i = 0; i < r.arm.joints; ++i) ASSERT_TRUE(std::isfinite(r.out->q[i]));
  }
  const float top = approachOf(r.out->axis_goal, 0.f);
  r.in.buttons = kPadDown;
  r.tick(3);
  EXPECT_LT(approachOf(r.out->axis_goal, 0.f), top - 0.01f) << "turning back acts at once";
}

TEST(OrientationHold, TheSafetyRulesStillHold) {
  Rig r(test::lynx());
  r.tick(5);
  r.press(kBtnTwo);
  r.in.buttons = kBtnDown;
  r.tilt(-30.f, 20.f);
  r.tick(50);
  // Emergency hold: nothing moves; released, it resumes from where it is.
  r.press(kBtnHome);
  ASSERT_TRUE(r.ctl.held());
  const JointArray frozen = r.out->q;
  r.tick(50);
  EXPECT_EQ(r.out->q, frozen);
  EXPECT_EQ(r.out->leds, kLedsHold);
  r.press(kBtnHome);
  EXPECT_TRUE(r.ctl.orientationActive());
  // Input lost with the pose task running: stops, resumes without a jump.
  r.reporting = false;
  r.tick(40);
  ASSERT_NE(r.out->flags & kFlagInputLost, 0);
  const JointArray stopped = r.out->q;
  r.tick(20);
  EXPECT_EQ(r.out->q, stopped);
  r.reporting = true;
  JointArray prev = r.out->q;
  for (int k = 0; k < 50; ++k) {
    r.tick();
    for (int i = 0; i < 5; ++i) ASSERT_LE(std::fabs(r.out->q[i] - prev[i]), maxStep(r) * 1.001f);
    prev = r.out->q;
  }
  // A limit narrowed past the pose ramps in at the joint's speed.
  TeleopConfig cfg = r.ctl.config();
  IkParams ik = r.ctl.ikParams();
  ik.limits.max[3] = r.out->q[3] - 0.3f;
  ASSERT_TRUE(r.ctl.configure(cfg, ik));
  prev = r.out->q;
  for (int k = 0; k < 100; ++k) {
    r.tick();
    for (int i = 0; i < 5; ++i) ASSERT_LE(std::fabs(r.out->q[i] - prev[i]), maxStep(r) * 1.001f) << k;
    prev = r.out->q;
  }
  EXPECT_LE(r.out->q[3], ik.limits.max[3] + 1e-6f);
}

TEST(OrientationHold, ToggledEveryTickWhileMoving) {
  for (const ArmDescriptor* arm : kAllArms) {
    SCOPED_TRACE(arm->name);
    Rig r(*arm);
    r.tick(5);
    r.tilt(30.f, -25.f);
    JointArray prev = r.out->q;
    for (int k = 0; k < 600; ++k) {
      r.in.buttons = (k % 2 ? uint32_t(kBtnTwo) : 0u) | kBtnUp;  // a press every other tick: a toggle each time
      r.tick();
      for (int i = 0; i < arm->joints; ++i) {
        ASSERT_TRUE(std::isfinite(r.out->q[i]));
        ASSERT_LE(std::fabs(r.out->q[i] - prev[i]), maxStep(r) * 1.001f + 1e-6f) << k;
        const JointLimits& lim = r.ctl.limitsInForce();
        if (lim.limited[i]) {
          ASSERT_GE(r.out->q[i], lim.min[i]);
          ASSERT_LE(r.out->q[i], lim.max[i]);
        }
      }
      prev = r.out->q;
    }
  }
}

TEST(OrientationHold, AtASingularWristAndOverTheWaistAxis) {
  // Lynx 6 stretched out (elbow straight: the arm's singular pose), tool
  // pointing down, then the target pulled back over the waist axis (its
  // azimuth undefined) and beyond.
  Rig r(test::lynx());
  r.tick(5);
  r.press(kBtnTwo);
  r.in.buttons = kBtnUp;
  r.tick(400);  // forward to the end of reach
  r.in.buttons = kBtnDown;
  r.tilt(-40.f, 0.f);
  JointArray prev = r.out->q;
  for (int k = 0; k < 2000; ++k) {
    r.tick();
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(std::isfinite(r.out->q[i])) << k;
      ASSERT_LE(std::fabs(r.out->q[i] - prev[i]), maxStep(r) * 1.001f + 1e-6f) << k;
    }
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(std::isfinite(r.out->axis_goal[i])) << k;
    prev = r.out->q;
  }
}

struct Rng {
  uint32_t s;
  uint32_t next() {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  }
  float uni(float lo, float hi) { return lo + (hi - lo) * float(next() % 100000u) / 100000.f; }
  bool chance(float p) { return uni(0.f, 1.f) < p; }
};

// Random sessions with the pose task on most of the time, on every device.
TEST(OrientationHold, RandomSessionsWithThePoseTaskStayInLimitsWithoutNaN) {
  for (const ArmDescriptor* arm : kAllArms) {
    for (uint32_t seed : {0x1234567u, 0x9E3779B9u}) {
      SCOPED_TRACE(arm->name);
      Rig r(*arm);
      Rng rng{seed};
      const int n = arm->joints;
      JointArray prev = r.out->q;
      int pose_ticks = 0;
      for (int k = 0; k < 20000; ++k) {
        if (k % 30 == 0) {
          const InputDevice devs[] = {InputDevice::kWiiRemote, InputDevice::kWiiNunchuk, InputDevice::kGamepad};
          if (rng.chance(0.05f)) r.in.device = devs[rng.next() % 3];
          r.in.accel_valid = r.in.device != InputDevice::kGamepad && !rng.chance(0.05f);
          uint32_t b = 0;
          for (int bit = 0; bit < 16; ++bit)
            if (rng.chance(bit == 7 || bit == 5 ? 0.15f : 0.12f)) b |= 1u << bit;  // 2 / East: the toggle
          if (rng.chance(0.5f)) b &= ~uint32_t(kBtnHome | kPadSystem | kBtnPlus | kPadStart);
          r.in.buttons = b;
          for (auto& a : r.in.axes) a = axisAt(rng.uni(-1.f, 1.f));
          r.tilt(rng.uni(-70.f, 70.f), rng.uni(-70.f, 70.f));
          r.reporting = !rng.chance(0.03f);
          r.in.connected = !rng.chance(0.02f);
          if (rng.chance(0.3f) && !r.ctl.orientationOn()) r.ctl.setOrientationHold(true);
        }
        r.tick();
        if (r.out->flags & kFlagOrientHold) ++pose_ticks;
        const JointLimits& lim = r.ctl.limitsInForce();
        for (int i = 0; i < n; ++i) {
          ASSERT_TRUE(std::isfinite(r.out->q[i])) << "tick " << k;
          if (lim.limited[i]) {
            ASSERT_GE(r.out->q[i], lim.min[i]) << "tick " << k << " joint " << i;
            ASSERT_LE(r.out->q[i], lim.max[i]) << "tick " << k << " joint " << i;
          }
          const float cap = r.ctl.ikParams().max_step[i];
          if (cap > 0.f) {
            ASSERT_LE(std::fabs(r.out->q[i] - prev[i]), cap * 1.001f + 1e-6f) << "tick " << k;
          }
        }
        if (r.out->flags & (kFlagHold | kFlagInputLost | kFlagDisconnected)) {
          ASSERT_EQ(r.out->q, prev) << k;
        }
        prev = r.out->q;
      }
      if (arm != &kArmKesla2024) {
        EXPECT_GT(pose_ticks, 5000) << "the pose task ran";
      }
    }
  }
}

}  // namespace
}  // namespace wiiarm
