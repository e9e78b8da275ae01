// Mini SSC II byte streams through ServoOutput: golden bytes for the Lynx 6,
// change-only sending, the per-tick byte budget with most-stale-first round
// robin, and refusals (nothing emitted, 255 only ever as the sync byte).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "servo_test_support.h"

using namespace wiiarm;
using namespace wiiarm::testing;

namespace {

using Bytes = std::vector<uint8_t>;

// Servo ids of a Mini SSC stream made of whole commands.
std::vector<int> idsOf(const Bytes& b) {
  std::vector<int> ids;
  for (size_t i = 0; i + 2 < b.size(); i += 3) ids.push_back(b[i + 1]);
  return ids;
}

void expectWellFormed(const Bytes& b) {
  ASSERT_EQ(b.size() % 3, 0u);
  for (size_t i = 0; i < b.size(); ++i) {
    if (i % 3 == 0)
      ASSERT_EQ(b[i], 255) << "byte " << i;
    else
      ASSERT_LE(b[i], 254) << "byte " << i;
  }
}

struct Rig {
  RecordingSerial serial;
  ServoOutput out{&serial, nullptr};
  explicit Rig(uint32_t baud = 115200, uint32_t period_us = 10000) {
    EXPECT_EQ(out.configure(servoMapOf(kArmLynx6), cfgOf(OutputKind::kMiniSsc, baud, period_us)),
              ConfigError::kNone);
  }
};

}  // namespace

TEST(MiniSsc, Lynx6HomePoseGoldenBytes) {
  Rig rig;
  rig.out.update(lynxHome(), 0.f);
  // waist 0 deg, shoulder 90, elbow -90, wrist -90 (inverted), wrist rotate 80, gripper open.
  const Bytes golden = {255, 0, 127, 255, 1, 96, 255, 2, 69, 255, 3, 120, 255, 4, 127, 255, 5, 60};
  ASSERT_EQ(rig.serial.writes.size(), 1u);
  EXPECT_EQ(rig.serial.bytes, golden);
  EXPECT_EQ(rig.out.status().sent_mask, 0x3F);
  EXPECT_EQ(rig.out.status().refused_mask, 0);
  EXPECT_EQ(rig.out.status().bytes_total, 18u);
}

TEST(MiniSsc, InvertedWristGoldenBytes) {
  Rig rig;
  JointArray q = lynxHome();
  rig.out.update(q, 0.f);
  rig.serial.clear();
  q[3] = 0.f;  // wrist at 0 deg -> raw 0
  rig.out.update(q, 0.f);
  EXPECT_EQ(rig.serial.bytes, (Bytes{255, 3, 0}));
  rig.serial.clear();
  q[3] = -kPi;  // -180 deg -> raw 240
  rig.out.update(q, 0.f);
  EXPECT_EQ(rig.serial.bytes, (Bytes{255, 3, 240}));
}

TEST(MiniSsc, OnlyChangedChannelsAreSent) {
  Rig rig;
  JointArray q = lynxHome();
  rig.out.update(q, 0.f);
  rig.serial.clear();
  rig.out.update(q, 0.f);
  EXPECT_TRUE(rig.serial.bytes.empty());
  EXPECT_TRUE(rig.serial.writes.empty()) << "no empty writes either";

  q[0] = 90 * kDeg;  // waist to the end
  rig.out.update(q, 1.f);  // and close the gripper
  EXPECT_EQ(rig.serial.bytes, (Bytes{255, 0, 254, 255, 5, 120}));

  // A change smaller than one count is no change on the wire.
  rig.serial.clear();
  q[1] += 0.1f * kDeg;
  rig.out.update(q, 1.f);
  EXPECT_TRUE(rig.serial.bytes.empty());
}

TEST(MiniSsc, ResendRepeatsEverything) {
  Rig rig;
  rig.out.update(lynxHome(), 0.f);
  rig.serial.clear();
  rig.out.resend();
  rig.out.update(lynxHome(), 0.f);
  EXPECT_EQ(rig.serial.bytes.size(), 18u);
}

TEST(MiniSsc, BudgetAt9600BaudSendsThreeServosPerTick) {
  // 9600 baud 8N1 = 960 bytes/s; a 10 ms tick carries 9.6 bytes = three commands.
  EXPECT_EQ(serialBytesPerPeriod(9600, 10000), 9u);
  EXPECT_EQ(serialBytesPerPeriod(115200, 10000), 115u);
  Rig rig(9600);
  rig.out.update(lynxHome(), 0.f);
  EXPECT_EQ(rig.serial.bytes, (Bytes{255, 0, 127, 255, 1, 96, 255, 2, 69}));
  EXPECT_EQ(rig.out.status().pending_mask, 0x38);
  rig.serial.clear();
  rig.out.update(lynxHome(), 0.f);
  EXPECT_EQ(rig.serial.bytes, (Bytes{255, 3, 120, 255, 4, 127, 255, 5, 60}));
  EXPECT_EQ(rig.out.status().pending_mask, 0);
  rig.serial.clear();
  rig.out.update(lynxHome(), 0.f);
  EXPECT_TRUE(rig.serial.bytes.empty());
}

TEST(MiniSsc, At115200EverythingFitsInOneTick) {
  Rig rig(115200);
  JointArray q = lynxHome();
  for (int t = 0; t < 20; ++t) {
    for (int j = 0; j < 5; ++j) q[j] += (t % 2 ? 1.f : -1.f) * 2.f * kDeg;
    rig.serial.clear();
    rig.out.update(q, t % 2 ? 0.f : 1.f);
    EXPECT_EQ(rig.serial.bytes.size(), 18u) << "tick " << t;
    EXPECT_EQ(rig.out.status().pending_mask, 0);
  }
}

TEST(MiniSsc, StaleChannelsGoFirstSoNoneStarves) {
  Rig rig(9600);
  JointArray q = lynxHome();
  rig.out.update(q, 0.f);  // sends 0, 1, 2; 3, 4, 5 wait
  EXPECT_EQ(idsOf(rig.serial.bytes), (std::vector<int>{0, 1, 2}));
  // The waist keeps moving every tick; the waiting channels still go next.
  rig.serial.clear();
  q[0] += 2 * kDeg;
  rig.out.update(q, 0.f);
  EXPECT_EQ(idsOf(rig.serial.bytes), (std::vector<int>{3, 4, 5}));
  rig.serial.clear();
  q[0] += 2 * kDeg;
  rig.out.update(q, 0.f);
  EXPECT_EQ(idsOf(rig.serial.bytes), (std::vector<int>{0}));
}

TEST(MiniSsc, RoundRobinUnderContinuousMotion) {
  // Every servo moves steadily (by about a count per tick) at 9600 baud, twice
  // as much change as the line carries: each gets every other tick, none waits.
  Rig rig(9600);
  JointArray q = lynxHome();
  const float step[5] = {0.8f * kDeg, 0.8f * kDeg, 0.8f * kDeg, 0.8f * kDeg, 0.8f * kDeg};
  int last_sent[6] = {-1, -1, -1, -1, -1, -1};
  int count[6] = {};
  int max_gap = 0;
  for (int t = 0; t < 100; ++t) {
    for (int j = 0; j < 5; ++j) q[j] += step[j];
    rig.serial.clear();
    rig.out.update(q, 0.01f * static_cast<float>(t));
    ASSERT_EQ(rig.out.status().refused_mask, 0) << "tick " << t;
    ASSERT_LE(rig.serial.bytes.size(), 12u) << "at most 9.6 bytes/tick plus one carried command";
    expectWellFormed(rig.serial.bytes);
    for (int id : idsOf(rig.serial.bytes)) {
      if (last_sent[id] >= 0 && t - last_sent[id] > max_gap) max_gap = t - last_sent[id];
      last_sent[id] = t;
      ++count[id];
    }
  }
  EXPECT_LE(max_gap, 2);
  for (int id = 0; id < 6; ++id) EXPECT_GE(count[id], 45) << "id " << id;
}

TEST(MiniSsc, SlowLineStillMakesProgress) {
  // 2400 baud: 2.4 bytes per 10 ms tick, less than one command; the carried
  // budget still gets every servo out, one command at a time.
  Rig rig(2400);
  size_t total = 0;
  int ticks = 0;
  for (; ticks < 100 && total < 18; ++ticks) {
    rig.serial.clear();
    rig.out.update(lynxHome(), 0.f);
    ASSERT_LE(rig.serial.bytes.size(), 3u);
    total += rig.serial.bytes.size();
  }
  EXPECT_EQ(total, 18u);
  EXPECT_LE(ticks, 10);  // 18 bytes at 240 bytes/s = 75 ms
}

TEST(MiniSsc, OutOfRangeIsRefusedAndNothingIsSent) {
  Rig rig;
  JointArray q = lynxHome();
  q[0] = 100 * kDeg;  // waist beyond +90
  rig.out.update(q, 0.f);
  EXPECT_EQ(idsOf(rig.serial.bytes), (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(rig.out.status().refused_mask, 0x01);
  EXPECT_EQ(rig.out.status().last_refusal, CalStatus::kOutOfRange);
  EXPECT_EQ(rig.out.status().last_refused_slot, 0);
  EXPECT_EQ(rig.out.status().refused_total, 1u);
  // Back in range: sent, refusal cleared for this tick.
  rig.serial.clear();
  q[0] = 0.f;
  rig.out.update(q, 0.f);
  EXPECT_EQ(rig.serial.bytes, (Bytes{255, 0, 127}));
  EXPECT_EQ(rig.out.status().refused_mask, 0);
}

TEST(MiniSsc, NaNEmitsNothingForThatServo) {
  Rig rig;
  JointArray q = lynxHome();
  rig.out.update(q, 0.f);
  rig.serial.clear();
  q[1] = std::numeric_limits<float>::quiet_NaN();
  q[2] += 10 * kDeg;
  rig.out.update(q, std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(idsOf(rig.serial.bytes), (std::vector<int>{2}));
  EXPECT_EQ(rig.out.status().refused_mask, (1u << 1) | (1u << 5));
  EXPECT_EQ(rig.out.status().last_refusal, CalStatus::kNotFinite);
}

TEST(MiniSsc, AllNaNEmitsNothingAtAll) {
  Rig rig;
  JointArray q;
  q.fill(std::numeric_limits<float>::quiet_NaN());
  rig.out.update(q, std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(rig.serial.writes.empty());
  EXPECT_EQ(rig.out.status().refused_mask, 0x3F);
}

TEST(MiniSsc, SyncByteNeverAppearsAsIdOrPosition) {
  // Deterministic fuzz: values around and beyond every range, NaN and inf,
  // at several line speeds. The stream must always parse as 255, id, pos.
  uint32_t seed = 12345u;
  auto rnd = [&seed]() {
    seed = seed * 1664525u + 1013904223u;
    return (seed >> 8) / 16777216.f;
  };
  for (uint32_t baud : {2400u, 9600u, 38400u, 115200u}) {
    Rig rig(baud);
    for (int t = 0; t < 500; ++t) {
      JointArray q{};
      for (int j = 0; j < 5; ++j) {
        const JointSpec& js = kArmLynx6.joint[j];
        const float span = js.max - js.min;
        q[j] = js.min - 0.2f * span + 1.4f * span * rnd();
        const float r = rnd();
        if (r < 0.03f) q[j] = std::numeric_limits<float>::quiet_NaN();
        else if (r < 0.05f) q[j] = std::numeric_limits<float>::infinity();
      }
      rig.out.update(q, -0.2f + 1.4f * rnd());
    }
    expectWellFormed(rig.serial.bytes);
    for (int id : idsOf(rig.serial.bytes)) ASSERT_LE(id, 5);
    EXPECT_GT(rig.serial.bytes.size(), 0u);
  }
}

TEST(MiniSsc, ConfigErrorsDisableTheOutput) {
  RecordingSerial serial;
  ServoMap dup = servoMapOf(kArmLynx6);
  dup.gripper.channel = 0;  // same id as the waist
  ServoOutput out(&serial, nullptr);
  EXPECT_EQ(out.configure(dup, cfgOf(OutputKind::kMiniSsc)), ConfigError::kDuplicateChannel);
  EXPECT_EQ(out.status().kind, OutputKind::kNone);
  EXPECT_EQ(out.status().config_error_slot, 5);
  out.update(lynxHome(), 0.f);
  EXPECT_TRUE(serial.writes.empty());

  ServoMap bad_id = servoMapOf(kArmLynx6);
  bad_id.joint[2].channel = 255;  // the sync byte
  EXPECT_EQ(out.configure(bad_id, cfgOf(OutputKind::kMiniSsc)), ConfigError::kBadChannel);
  out.update(lynxHome(), 0.f);
  EXPECT_TRUE(serial.writes.empty());

  ServoOutput no_serial(nullptr, nullptr);
  EXPECT_EQ(no_serial.configure(servoMapOf(kArmLynx6), cfgOf(OutputKind::kMiniSsc)), ConfigError::kNoSink);
  no_serial.update(lynxHome(), 0.f);  // must not crash
  EXPECT_EQ(out.configure(servoMapOf(kArmLynx6), cfgOf(OutputKind::kMiniSsc, 0)), ConfigError::kBadBaud);
}

TEST(MiniSsc, KindNoneEmitsNothingButStillReportsRefusals) {
  RecordingSerial serial;
  RecordingPwm pwm;
  ServoOutput out(&serial, &pwm);
  EXPECT_EQ(out.configure(servoMapOf(kArmLynx6), cfgOf(OutputKind::kNone)), ConfigError::kNone);
  JointArray q = lynxHome();
  q[4] = std::numeric_limits<float>::quiet_NaN();
  out.update(q, 0.f);
  EXPECT_TRUE(serial.writes.empty());
  EXPECT_TRUE(pwm.calls.empty());
  EXPECT_EQ(out.status().refused_mask, 1u << 4);
  EXPECT_EQ(out.frame().slot[0].raw, 127);
}

TEST(OutputKind, NamesRoundTrip) {
  for (OutputKind k : {OutputKind::kNone, OutputKind::kMiniSsc, OutputKind::kSsc32, OutputKind::kPwm}) {
    OutputKind parsed = OutputKind::kNone;
    ASSERT_TRUE(parseOutputKind(outputKindName(k), &parsed));
    EXPECT_EQ(parsed, k);
  }
  OutputKind keep = OutputKind::kPwm;
  EXPECT_FALSE(parseOutputKind("minissc", &keep));
  EXPECT_EQ(keep, OutputKind::kPwm);
  EXPECT_FALSE(parseOutputKind(nullptr, &keep));
  EXPECT_STREQ(configErrorName(ConfigError::kDuplicateChannel), "duplicate_channel");
}


TEST(SendTracker, ForgetsOnlyTheLongestUnusedChannels) {
  SendTracker t;
  for (int ch = 0; ch < 40; ++ch) t.markSent(static_cast<uint8_t>(ch), 100);
  EXPECT_FALSE(t.changed(39, 100));
  EXPECT_TRUE(t.changed(0, 100)) << "the oldest is forgotten first";
  uint8_t channels[kServoSlots] = {39, 38, 0, 0, 0, 0, 0};
  uint8_t ord[kServoSlots];
  EXPECT_EQ(t.order(0x03, channels, ord), 2);
  EXPECT_EQ(ord[0], 1) << "channel 38 was sent before 39";
}
