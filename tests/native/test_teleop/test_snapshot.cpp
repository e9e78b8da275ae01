// The teleop state snapshot (teleop_snapshot.h): captured at any tick of a
// session and restored into a second controller of the same arm and
// settings, every following tick is bit-identical -- on every arm, while
// tilting (filter mid-transient), homing, held, with the remote lost, while
// narrowed limits ramp, in each mode, right after a button press. And the
// test can fail: a restore that forgets the solver history or the tilt
// filter differs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "rig.h"

namespace wiiarm {
namespace {

using test::Rig;

// A session as a pure function of the tick index: tilts that change all the
// time, every button now and then, a gap in the reports, a hold.
void inputAt(int k, Rig& r) {
  float p = 30.f * std::sin(0.021f * float(k)) + (k % 700 < 200 ? 15.f : 0.f);
  float q = 25.f * std::sin(0.013f * float(k) + 1.f);
  if (k % 523 >= 200 && k % 523 < 450) p = q = 0.f;  // level: a home run is not cancelled
  r.tilt(p, q);
  uint32_t b = 0;
  if (k % 97 < 20) b |= kBtnUp;
  if (k % 131 < 15) b |= kBtnRight;
  if (k % 211 < 30) b |= kBtnB;
  if (k % 173 < 9) b |= kBtnA;
  // Edge-triggered buttons held for a few ticks: a restore that forgot the
  // previous buttons would see a second press.
  if (k % 401 >= 50 && k % 401 < 55) b |= kBtnMinus;  // next mode
  if (k % 523 >= 300 && k % 523 < 304) b |= kBtnPlus;  // home
  if (k % 611 >= 100 && k % 611 < 104) b |= kBtnHome;  // hold on ...
  if (k % 611 >= 180 && k % 611 < 183) b |= kBtnHome;  // ... and off
  if (k % 157 >= 40 && k % 157 < 43) b |= kBtnOne;
  if (k % 113 < 10) b |= kBtnTwo;
  if (k % 523 >= 200 && k % 523 < 450) b &= kBtnPlus | kBtnB;  // nothing that cancels the home run
  // A Nunchuk plugged in for a while (a device change under a live
  // connection), its stick driving and C/Z pressed: the mapper's device and
  // edges are state too.
  const bool nunchuk = k % 800 >= 610 && k % 800 < 760;
  r.in.device = nunchuk ? InputDevice::kWiiNunchuk : InputDevice::kWiiRemote;
  r.in.axes[kAxisLX] = nunchuk ? int16_t(300.f * std::sin(0.05f * float(k))) : 0;
  r.in.axes[kAxisLY] = nunchuk ? int16_t(250.f * std::cos(0.031f * float(k))) : 0;
  if (nunchuk && k % 37 < 6) b |= kBtnC;
  if (nunchuk && k % 53 < 4) b |= kBtnZ;
  r.in.buttons = b;
  r.reporting = !(k % 900 >= 500 && k % 900 < 560);  // 600 ms without reports: input lost
  r.in.connected = !(k % 1300 >= 1200 && k % 1300 < 1230);
}

// Orientation hold in the Cartesian mode: 2 toggles it on, tilt drives the
// target, 1 held aims the tool now and then, the d-pad lifts, and 2 turns
// it off and on again later.
void orientAt(int k, Rig& r) {
  r.tilt(20.f * std::sin(0.017f * float(k)), 18.f * std::sin(0.011f * float(k) + 0.5f));
  uint32_t b = 0;
  if (k >= 30 && k < 34) b |= kBtnTwo;
  if (k >= 900 && k < 904) b |= kBtnTwo;     // off ...
  if (k >= 1000 && k < 1004) b |= kBtnTwo;   // ... and on
  if (k % 150 >= 60 && k % 150 < 90) b |= kBtnOne;  // aim
  if (k % 210 < 40) b |= kBtnUp;
  r.in.device = InputDevice::kWiiRemote;
  r.in.buttons = b;
  r.reporting = true;
  r.in.connected = true;
}

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// First field that differs, or "".
std::string difference(const TeleopOutput& x, const TeleopOutput& y, int joints) {
  for (int i = 0; i < joints; ++i)
    if (!sameBits(x.q[i], y.q[i])) return "q" + std::to_string(i);
  for (int i = 0; i < 3; ++i) {
    if (!sameBits(x.target[i], y.target[i])) return "target";
    if (!sameBits(x.ee[i], y.ee[i])) return "ee";
  }
  if (!sameBits(x.gripper, y.gripper)) return "gripper";
  if (x.mode != y.mode) return "mode";
  if (x.flags != y.flags) return "flags";
  if (x.limit_mask != y.limit_mask) return "limit_mask";
  if (x.leds != y.leds) return "leds";
  if (x.rumble_ms != y.rumble_ms) return "rumble";
  if (!sameBits(x.ik.lambda_used, y.ik.lambda_used) || x.ik.flags != y.ik.flags) return "ik";
  if (!sameBits(x.tilt.pitch, y.tilt.pitch) || !sameBits(x.tilt.roll, y.tilt.roll)) return "tilt";
  return "";
}

struct Outcome {
  int differs_at = -1;  // ticks after the restore, -1: identical throughout
  std::string field;
};

enum class Break { kNothing, kSolverHistory, kTiltFilter, kHeldAxis, kPrevButtons };

// A runs `start` ticks, B gets A's configuration and snapshot, both run
// `ticks` more with the same inputs.
using InputFn = void (*)(int, Rig&);

Outcome captureAndCompare(const ArmDescriptor& arm, int start, int ticks, Break brk = Break::kNothing,
                      bool narrowed = false, InputFn inputAt = &wiiarm::inputAt) {
  Rig a(arm);
  if (narrowed) {  // limits narrowed past the pose just before the capture: ramping
    for (int k = 0; k < start - 1; ++k) {
      inputAt(k, a);
      a.tick();
    }
    IkParams p = a.ctl.ikParams();
    const JointArray& q = a.ctl.output().q;
    for (int j = 0; j < arm.joints; ++j) {
      if (!p.limits.limited[j]) continue;
      const float range = p.limits.max[j] - p.limits.min[j];
      if (q[j] - 0.2f * range > p.limits.min[j] + 0.05f * range)
        p.limits.max[j] = q[j] - 0.2f * range;  // the pose is outside: it ramps in
      else
        p.limits.min[j] = q[j] + 0.2f * range;
    }
    EXPECT_TRUE(a.ctl.configure(a.ctl.config(), p));
    for (int k = start - 1; k < start; ++k) {
      inputAt(k, a);
      a.tick();
    }
    EXPECT_TRUE(a.out->flags & kFlagRamping) << arm.name;
  } else {
    for (int k = 0; k < start; ++k) {
      inputAt(k, a);
      a.tick();
    }
  }
  Rig b(arm);
  b.now = a.now;
  b.in = a.in;  // the remote's own memory (time of its last report): the telemetry carries its age
  EXPECT_TRUE(b.ctl.configure(a.ctl.config(), a.ctl.ikParams()));
  EXPECT_TRUE(b.ctl.restore(a.ctl.capture()));
  if (brk == Break::kSolverHistory) b.solver.engine().reset();
  if (brk == Break::kTiltFilter) {
    TeleopSnapshot s = b.ctl.capture();
    s.input.tilt.g[0] += 1.f;
    b.ctl.restore(s);
  }
  if (brk == Break::kHeldAxis) {
    TeleopSnapshot s = b.ctl.capture();
    s.axis_hold.approach += 0.05f;
    EXPECT_TRUE(b.ctl.restore(s));
  }
  if (brk == Break::kPrevButtons) {
    TeleopSnapshot s = b.ctl.capture();
    s.input.prev_buttons = 0;  // every held button would be pressed again
    EXPECT_TRUE(b.ctl.restore(s));
  }
  Outcome run;
  // Between ticks: the state (not the last step's report, which describes a tick).
  TeleopOutput xa = a.ctl.output(), xb = b.ctl.output();
  xa.ik = xb.ik = StepReport{};
  xa.rumble_ms = xb.rumble_ms = 0;
  if (!difference(xa, xb, arm.joints).empty()) {
    run.differs_at = 0;
    run.field = difference(xa, xb, arm.joints);
    return run;
  }
  for (int k = start; k < start + ticks; ++k) {
    inputAt(k, a);
    inputAt(k, b);
    a.tick();
    b.tick();
    const std::string d = difference(*a.out, *b.out, arm.joints);
    if (!d.empty()) {
      run.differs_at = k - start + 1;
      run.field = d;
      return run;
    }
  }
  return run;
}

TEST(TeleopSnapshot, RestoredControllerTicksIdenticallyOnEveryArm) {
  for (const ArmDescriptor* arm : kAllArms) {
    // Starts spread over the session: tilting, homing, held, lost, joint mode...
    // Every 47 ticks, and inside the windows where a button is held, a home
    // run goes on, the hold is on, the reports are gone.
    std::vector<int> starts = {1, 52, 100, 102, 180, 181, 302, 333, 380, 515, 1215};
    for (int k = 20; k < 2000; k += 47) starts.push_back(k);
    for (int start : starts) {
      const Outcome r = captureAndCompare(*arm, start, 1500);
      EXPECT_EQ(r.differs_at, -1) << arm->name << " from tick " << start << ": " << r.field << " after "
                                  << r.differs_at << " ticks";
    }
  }
}

TEST(TeleopSnapshot, CoversTheStatesThatMatter) {
  // The starts above do hit each state (else the test above proves little).
  Rig a(test::lynx());
  bool seen_nunchuk_move = false;
  bool seen_homing = false, seen_hold = false, seen_lost = false, seen_disconnected = false;
  bool seen_modes[kModeCount] = {};
  int homing_ticks = 0;
  for (int k = 0; k < 2600; ++k) {
    inputAt(k, a);
    a.tick();
    homing_ticks += (a.out->flags & kFlagHoming) != 0;
    seen_homing |= (a.out->flags & kFlagHoming) != 0;
    seen_hold |= (a.out->flags & kFlagHold) != 0;
    seen_lost |= (a.out->flags & kFlagInputLost) != 0;
    seen_disconnected |= (a.out->flags & kFlagDisconnected) != 0;
    seen_modes[int(a.out->mode)] = true;
    seen_nunchuk_move |= a.in.device == InputDevice::kWiiNunchuk && a.in.axes[kAxisLX] != 0 &&
                         !(a.out->flags & (kFlagHold | kFlagHoming));
  }
  EXPECT_TRUE(seen_nunchuk_move) << "the Nunchuk drives for some starts";
  EXPECT_TRUE(seen_homing && seen_hold && seen_lost && seen_disconnected);
  EXPECT_GT(homing_ticks, 20) << "home runs long enough to capture one mid-way";
  for (bool m : seen_modes) EXPECT_TRUE(m);
}

TEST(TeleopSnapshot, WhileNarrowedLimitsRamp) {
  for (const ArmDescriptor* arm : kAllArms) {
    bool any = false;
    for (int j = 0; j < arm->joints; ++j) any |= arm->joint[j].limited;
    if (!any) continue;  // the Workpartner's joints are all unlimited
    const Outcome r = captureAndCompare(*arm, 260, 800, Break::kNothing, true);
    EXPECT_EQ(r.differs_at, -1) << arm->name << ": " << r.field << " after " << r.differs_at;
  }
}

TEST(TeleopSnapshot, ARestoreWithoutTheSolverHistoryDiffers) {
  // Proof that the comparison can fail: the Chan-Dubey weights remember the
  // last step's gradient, and near a limit that changes the next steps.
  int differed = 0;
  for (int start = 20; start < 2000; start += 47)
    differed += captureAndCompare(test::lynx(), start, 1500, Break::kSolverHistory).differs_at > 0;
  EXPECT_GT(differed, 0);
  EXPECT_GT(captureAndCompare(test::lynx(), 180, 400, Break::kTiltFilter).differs_at, 0);
}

TEST(TeleopSnapshot, WithOrientationHeld) {
  // Restored mid-way through a session with the tool axis held, aiming and
  // toggling: identical; and the held axis and the mapper's button edges
  // are in the snapshot for a reason (forgetting either differs).
  int axis = 0, edges = 0, held = 0;
  for (const ArmDescriptor* arm : kAllArms) {
    for (int start = 35; start < 1400; start += 53) {
      const Outcome r = captureAndCompare(*arm, start, 600, Break::kNothing, false, orientAt);
      EXPECT_EQ(r.differs_at, -1) << arm->name << " from tick " << start << ": " << r.field << " after "
                                  << r.differs_at << " ticks";
      if (arm != &test::lynx()) continue;
      axis += captureAndCompare(*arm, start, 600, Break::kHeldAxis, false, orientAt).differs_at > 0;
      edges += captureAndCompare(*arm, start, 600, Break::kPrevButtons, false, orientAt).differs_at >= 0;
    }
  }
  Rig a(test::lynx());
  for (int k = 0; k < 1400; ++k) {
    orientAt(k, a);
    a.tick();
    held += (a.out->flags & kFlagOrientHold) != 0;
  }
  EXPECT_GT(held, 1000) << "the session holds the tool axis most of the time";
  EXPECT_GT(axis, 10);
  EXPECT_GT(edges, 2);
}

TEST(TeleopSnapshot, RefusesGarbage) {
  Rig a(test::lynx());
  a.tick(5);
  TeleopSnapshot s = a.ctl.capture();
  const TeleopOutput before = a.ctl.output();
  s.q[1] = NAN;
  EXPECT_FALSE(a.ctl.restore(s));
  s = a.ctl.capture();
  s.mode = 7;
  EXPECT_FALSE(a.ctl.restore(s));
  s = a.ctl.capture();
  s.input.tilt.g[2] = INFINITY;
  EXPECT_FALSE(a.ctl.restore(s));
  s = a.ctl.capture();
  s.q[1] = s.limit_max[1] + 0.5f;  // outside the limits in force: a servo would jump there
  EXPECT_FALSE(a.ctl.restore(s));
  s = a.ctl.capture();
  s.limit_min[1] = s.q[1];  // limits in force narrower than the configured ones
  s.limit_max[1] = s.q[1];
  EXPECT_FALSE(a.ctl.restore(s));
  s = a.ctl.capture();
  s.gripper = 2.f;
  EXPECT_FALSE(a.ctl.restore(s));
  EXPECT_EQ(difference(before, a.ctl.output(), a.arm.joints), "");
}

TEST(TeleopSnapshot, RecentredFlagMarksEveryNewRestPose) {
  Rig r(test::lynx());
  r.tick(3);  // first good tick after start: the link fault ends, a re-center
  r.tilt(0, 0);
  r.tick(20);
  EXPECT_FALSE(r.out->flags & kFlagRecentred);
  r.in.buttons = kBtnOne;  // re-center
  r.tick();
  EXPECT_TRUE(r.out->flags & kFlagRecentred);
  r.tick();
  EXPECT_FALSE(r.out->flags & kFlagRecentred) << "one tick only";
  r.in.buttons = 0;
  r.tick();
  r.ctl.setMode(Mode::Spherical);  // from the console, between ticks
  r.tick();
  EXPECT_TRUE(r.out->flags & kFlagRecentred);
  r.tick();
  r.reporting = false;
  r.tick(40);
  EXPECT_TRUE(r.out->flags & kFlagInputLost);
  EXPECT_FALSE(r.out->flags & kFlagRecentred);
  r.reporting = true;
  r.tick();
  EXPECT_TRUE(r.out->flags & kFlagRecentred) << "reports are back";
}

}  // namespace
}  // namespace wiiarm
