// Every speed capped by the arm file (motion_bounds.h): a setting above the
// arm file's value, a zero, a NaN or a negative one never lets a servo move
// faster than the arm file says.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "governor_rig.h"

using namespace wiiarm;
using namespace wiiarm::testing;

namespace {

TEST(MotionBounds, TheArmFileCapsEverySpeed) {
  const ArmDescriptor& arm = kArmLynx6;
  JointArray v{};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float settings[] = {100.f, 0.f, nan, -1.f, 0.5f};
  for (int i = 0; i < arm.joints; ++i) v[i] = settings[i];
  const MotionBounds b = motionBoundsFor(arm, v, 100.f, 300);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(b.max_speed[i], arm.joint[i].max_speed) << "joint " << i;
  EXPECT_EQ(b.max_speed[4], 0.5f) << "a lower setting stands";
  EXPECT_EQ(b.gripper_speed, arm.gripper.speed) << "speed.gripper 100 moved the gripper in one tick";
  EXPECT_EQ(b.input_timeout_ms, 300);
}

TEST(MotionBounds, GripperAtSpeedGripper100TakesTheArmFilesTime) {
  Rig rig;
  rig.bounds = motionBoundsFor(kArmLynx6, JointArray{}, 100.f, 300);
  ASSERT_EQ(rig.configure(), ConfigError::kNone);
  rig.out.assume(lynxHome(), 0.f);
  int ticks = 0;
  while (ticks < 1000 && rig.pos[5] != kArmLynx6.gripper.raw_closed) {
    rig.tick(lynxHome(), 1.f);
    ++ticks;
  }
  // Full travel at the arm file's 1/s: about 100 ticks of 10 ms, never one.
  EXPECT_NEAR(ticks, 1.f / (kArmLynx6.gripper.speed * 0.01f), 2.f);
}

}  // namespace
