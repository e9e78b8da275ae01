// The application loop as the device runs it: control rates that do not
// divide 1000, a tuning flood at the control rate, limits and calibrations
// changed while the arm moves, and saves that must never stall the loop.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app_rig.h"
#include "wiiarm/servo_frame.h"

namespace wiiarm {
namespace {

using test::AppRig;

TEST(ControlRate, TargetMovesAtSpeedLinearAtRatesThatDoNotDivide1000) {
  // 300 Hz used to run at 333 (3 ms ticks) while teleop integrated 1/300 s
  // per tick: the target moved 11 % too fast (450 Hz: 500, 11 %; 150: 153).
  for (int hz : {150, 300, 450}) {
    SCOPED_TRACE(hz);
    AppRig r;
    ASSERT_EQ(r.command("set ctl.hz " + std::to_string(hz)), "ok ctl.hz " + std::to_string(hz));
    r.remote.pitch_deg = 60.f;  // beyond tilt.full: full speed up (z)
    r.run(1000);
    const float z0 = r.app.lastOutput().target[2];
    const uint64_t t0 = r.clock.us;
    const uint32_t ticks0 = r.app.stats().ticks;
    r.run(1000);
    ASSERT_FALSE(r.app.lastOutput().flags & kFlagTargetClamped);
    const double s = double(r.clock.us - t0) * 1e-6;
    const double speed = (r.app.lastOutput().target[2] - z0) / s;
    EXPECT_NEAR(speed, 0.05, 0.05 * 0.01);  // speed.linear of the Lynx 6, within 1 %
    EXPECT_NEAR(double(r.app.stats().ticks - ticks0) / s, hz, hz * 0.005);
    EXPECT_EQ(r.app.stats().late_ticks, 0u);
    EXPECT_NE(r.command("status").find("\"ctl_hz\":"), std::string::npos);
  }
}

TEST(ServoFlood, ASetEveryTickKeepsEveryMovingServoSentAndNothingJumps) {
  // The hostile tester's flood: one `set` per 10 ms for 2 s at 9600 baud
  // while joints, wrist and gripper move. Every servo whose command changes
  // is sent within two ticks (three commands fit a tick, six servos).
  AppRig r;
  r.command("set out.kind mini_ssc");
  r.command("mode joint");
  r.remote.roll_deg = 25.f;
  r.remote.pitch_deg = 20.f;
  r.remote.buttons = kBtnRight | kBtnUp | kBtnB;  // wrist, a joint, the gripper
  r.run(300);
  const ServoMap map = servoMapOf(*findArm("lynx6"));
  uint64_t worst_wait = 0;
  std::map<int, uint64_t> stale_since;
  for (int k = 0; k < 200; ++k) {
    r.port.type(std::string("set ik.lambda ") + (k % 2 ? "0.05" : "0.051"));
    for (int step = 0; step < 100; ++step) {  // 10 ms
      r.app.poll();
      r.clock.us += 100;
    }
    const ServoFrame want = computeServoFrame(map, r.app.lastOutput().q, r.app.lastOutput().gripper);
    for (int i = 0; i < want.count; ++i) {
      const int ch = want.slot[i].channel;
      if (std::abs(r.board.pos[ch] - want.slot[i].raw) <= 1) {
        stale_since.erase(ch);
        continue;
      }
      const uint64_t since = stale_since.emplace(ch, r.clock.us).first->second;
      worst_wait = std::max(worst_wait, r.clock.us - since);
    }
  }
  EXPECT_LE(worst_wait, 20000u) << "a moving servo waited longer than the 9600 baud budget forces";
  EXPECT_LE(r.board.worst_step, 4) << "counts between two commands to one servo";
}

TEST(Ramp, NarrowedLimitIsFlaggedInStatusAndAnnouncedOnceEachWay) {
  AppRig r;
  r.run(100);
  ASSERT_EQ(r.command("set j0.max -1.0"), "ok j0.max -1");
  r.run(20);
  EXPECT_TRUE(r.app.lastOutput().flags & kFlagRamping);
  const std::string st = r.command("status");
  EXPECT_NE(st.find("\"flags\":"), std::string::npos);
  r.run(1500);
  EXPECT_LE(r.app.lastOutput().q[0], -1.0f);
  EXPECT_FALSE(r.app.lastOutput().flags & kFlagRamping);
  size_t on = 0, off = 0;
  for (size_t p = r.port.out.find("\"event\":\"ramp\",\"on\":true"); p != std::string::npos;
       p = r.port.out.find("\"event\":\"ramp\",\"on\":true", p + 1))
    ++on;
  for (size_t p = r.port.out.find("\"event\":\"ramp\",\"on\":false"); p != std::string::npos;
       p = r.port.out.find("\"event\":\"ramp\",\"on\":false", p + 1))
    ++off;
  EXPECT_EQ(on, 1u);
  EXPECT_EQ(off, 1u);
}

TEST(Ramp, CalibrationChangeMovesTheServoNotQ) {
  AppRig r;
  r.command("set out.kind mini_ssc");
  r.run(100);
  ASSERT_EQ(r.board.pos[0], 127);
  const JointArray q = r.app.lastOutput().q;
  r.command("set j0.raw_b 100");  // 0 deg is now raw 50
  r.run(20);
  const std::string st = r.command("status");
  EXPECT_NE(st.find("\"flags\":2560"), std::string::npos) << st;  // ramping (a servo), nothing else
  r.run(2000);
  EXPECT_EQ(r.board.pos[0], 50);
  EXPECT_LE(r.board.worst_step, 2);
  EXPECT_EQ(r.app.lastOutput().q, q);
}

TEST(Ramp, AnotherArmMidMotionRampsEveryServo) {
  AppRig r;
  r.command("set out.kind mini_ssc");
  r.remote.pitch_deg = 30.f;
  r.run(500);
  ASSERT_EQ(r.command("arm kesla2024").rfind("ok arm kesla2024", 0), 0u);
  r.command("set out.kind mini_ssc");  // the arm's defaults drive nothing until told
  r.board.worst_step = 0;
  r.run(5000);
  EXPECT_LE(r.board.worst_step, 4);
}

TEST(Store, ASlowSaveNeverStallsTheLoop) {
  AppRig r;
  r.run(100);
  r.store.delay_polls = 3000;  // 0.3 s: an NVS commit that takes its time
  const uint32_t ticks0 = r.app.stats().ticks;
  r.port.type("save");
  r.run(200);
  EXPECT_TRUE(r.store.busy());
  EXPECT_EQ(r.port.replies().size(), 0u) << "no reply before the write completes";
  EXPECT_NEAR(r.app.stats().ticks - ticks0, 20, 1) << "the loop ran on";
  r.run(200);
  ASSERT_FALSE(r.port.replies().empty());
  EXPECT_EQ(r.port.replies().back().rfind("ok saved", 0), 0u);
  EXPECT_EQ(r.app.stats().late_ticks, 0u);
}

}  // namespace
}  // namespace wiiarm
