// Bluepad32 gamepad bits of a Wii Remote -> physical buttons (bp32_map),
// per table 2.3 of the research notes / uni_hid_parser_wii.c.
#include <gtest/gtest.h>

#include "wiiarm/bluepad32_wii_map.h"

using namespace wiiarm;
using namespace wiiarm::bp32;

TEST(Bp32Map, AccelModeDpadIsRotated) {
  EXPECT_EQ(wiiButtons(kDpadLeft, 0, 0), kBtnUp);
  EXPECT_EQ(wiiButtons(kDpadRight, 0, 0), kBtnDown);
  EXPECT_EQ(wiiButtons(kDpadDown, 0, 0), kBtnLeft);
  EXPECT_EQ(wiiButtons(kDpadUp, 0, 0), kBtnRight);
}

TEST(Bp32Map, AccelModeFaceButtonsAreRenamed) {
  EXPECT_EQ(wiiButtons(0, kButtonX, 0), kBtnA);
  EXPECT_EQ(wiiButtons(0, kButtonY, 0), kBtnB);
  EXPECT_EQ(wiiButtons(0, kButtonA, 0), kBtnOne);
  EXPECT_EQ(wiiButtons(0, kButtonB, 0), kBtnTwo);
}

TEST(Bp32Map, MiscButtons) {
  EXPECT_EQ(wiiButtons(0, 0, kMiscStart), kBtnPlus);
  EXPECT_EQ(wiiButtons(0, 0, kMiscSelect), kBtnMinus);
  EXPECT_EQ(wiiButtons(0, 0, kMiscSystem), kBtnHome);
  EXPECT_EQ(wiiButtons(0, 0, kMiscStart, WiiLayout::kVertical), kBtnPlus);
}

TEST(Bp32Map, EverythingAtOnceAndNothing) {
  const uint16_t all = kBtnUp | kBtnDown | kBtnLeft | kBtnRight | kBtnA | kBtnB | kBtnOne | kBtnTwo |
                       kBtnPlus | kBtnMinus | kBtnHome;
  EXPECT_EQ(wiiButtons(0x0F, kButtonA | kButtonB | kButtonX | kButtonY, kMiscStart | kMiscSelect | kMiscSystem),
            all);
  EXPECT_EQ(wiiButtons(0, 0, 0), 0);
  // Bits a Wii Remote never produces are ignored.
  EXPECT_EQ(wiiButtons(0xF0, kButtonShoulderL | kButtonShoulderR | 0xFFC0, 1u << 3), 0);
}

TEST(Bp32Map, VerticalLayout) {
  EXPECT_EQ(wiiButtons(kDpadUp, 0, 0, WiiLayout::kVertical), kBtnUp);
  EXPECT_EQ(wiiButtons(kDpadDown, 0, 0, WiiLayout::kVertical), kBtnDown);
  EXPECT_EQ(wiiButtons(kDpadLeft, 0, 0, WiiLayout::kVertical), kBtnLeft);
  EXPECT_EQ(wiiButtons(kDpadRight, 0, 0, WiiLayout::kVertical), kBtnRight);
  EXPECT_EQ(wiiButtons(0, kButtonB, 0, WiiLayout::kVertical), kBtnA);
  EXPECT_EQ(wiiButtons(0, kButtonA, 0, WiiLayout::kVertical), kBtnB);
  EXPECT_EQ(wiiButtons(0, kButtonX, 0, WiiLayout::kVertical), kBtnOne);
  EXPECT_EQ(wiiButtons(0, kButtonY, 0, WiiLayout::kVertical), kBtnTwo);
}

TEST(Bp32Map, IsConstexpr) {
  static_assert(wiiButtons(kDpadLeft, kButtonX, 0) == (kBtnUp | kBtnA), "compile-time mapping");
  static_assert(clampAccel(40000) == 32767 && clampAccel(-40000) == -32768 && clampAccel(-5) == -5, "clamp");
}

TEST(Bp32Sample, DisconnectedIsEmptyAndForgetsTheConnection) {
  LinkMemory mem;
  mem.accel_seen = true;
  mem.last_report_ms = 77;
  GamepadSnapshot g;
  g.connected = false;
  g.buttons = kButtonX;
  const InputSample s = makeRemoteSample(g, mem, 1000);
  EXPECT_FALSE(s.connected);
  EXPECT_FALSE(s.fresh);
  EXPECT_EQ(s.buttons, 0);
  EXPECT_FALSE(mem.accel_seen);
  EXPECT_EQ(mem.last_report_ms, 0u);
}

TEST(Bp32Sample, SidewaysModeHasNoAccelerometer) {
  LinkMemory mem;
  GamepadSnapshot g;
  g.connected = true;
  g.has_data = true;
  g.dpad = kDpadLeft;
  const InputSample s = makeRemoteSample(g, mem, 50);
  EXPECT_TRUE(s.connected);
  EXPECT_TRUE(s.fresh);
  EXPECT_FALSE(s.accel_valid);
  EXPECT_EQ(s.buttons, kBtnUp);
  EXPECT_EQ(s.last_report_ms, 50u);
}

TEST(Bp32Sample, AccelModeReportsRawCountsAndKeepsTheLastReportTime) {
  LinkMemory mem;
  GamepadSnapshot g;
  g.connected = true;
  g.has_data = true;
  g.accel[0] = -3;
  g.accel[1] = 2;
  g.accel[2] = 104;  // flat, buttons up: about +1 g on Z
  InputSample s = makeRemoteSample(g, mem, 100);
  EXPECT_TRUE(s.accel_valid);
  EXPECT_EQ(s.accel[0], -3);
  EXPECT_EQ(s.accel[1], 2);
  EXPECT_EQ(s.accel[2], 104);
  EXPECT_EQ(s.last_report_ms, 100u);
  // No new report: not fresh, same data, the report time stays.
  g.has_data = false;
  s = makeRemoteSample(g, mem, 140);
  EXPECT_FALSE(s.fresh);
  EXPECT_TRUE(s.accel_valid);
  EXPECT_EQ(s.last_report_ms, 100u);
  // A (hypothetical) exact zero vector later does not flip validity off.
  g.has_data = true;
  g.accel[0] = g.accel[1] = g.accel[2] = 0;
  s = makeRemoteSample(g, mem, 150);
  EXPECT_TRUE(s.accel_valid);
  EXPECT_EQ(s.last_report_ms, 150u);
}

TEST(Bp32Sample, VerticalLayoutIsPassedThrough) {
  LinkMemory mem;
  GamepadSnapshot g;
  g.connected = true;
  g.has_data = true;
  g.dpad = kDpadUp;
  EXPECT_EQ(makeRemoteSample(g, mem, 0, WiiLayout::kVertical).buttons, kBtnUp);
  EXPECT_EQ(makeRemoteSample(g, mem, 0).buttons, kBtnRight);
}

// Bluepad32 does not clear a Controller's data on disconnect: the buttons of
// the previous connection are still there until the new remote reports.
TEST(Bp32Sample, StaleButtonsBeforeTheFirstReportOfAConnectionAreIgnored) {
  LinkMemory mem;
  GamepadSnapshot g;
  g.connected = true;
  g.has_data = true;
  g.buttons = kButtonX;  // A held...
  g.misc = kMiscSystem;  // ...and Home
  g.accel[2] = 104;
  EXPECT_EQ(makeRemoteSample(g, mem, 10).buttons, kBtnA | kBtnHome);
  // The remote goes away with A and Home held; a new connection starts with
  // the same Controller data and no report yet.
  mem = LinkMemory{};  // what the link does on connect
  g.has_data = false;
  InputSample s = makeRemoteSample(g, mem, 2000);
  EXPECT_TRUE(s.connected);
  EXPECT_FALSE(s.fresh);
  EXPECT_EQ(s.buttons, 0);
  EXPECT_FALSE(s.accel_valid);
  EXPECT_EQ(s.accel[2], 0);
  EXPECT_EQ(s.last_report_ms, 0u);
  s = makeRemoteSample(g, mem, 2010);  // still nothing new
  EXPECT_EQ(s.buttons, 0);
  // The first report of the new connection counts, and from then on the
  // Controller's data is this remote's (reports come on change only).
  g.has_data = true;
  g.buttons = 0;
  g.misc = 0;
  EXPECT_EQ(makeRemoteSample(g, mem, 2020).buttons, 0);
  g.has_data = true;
  g.buttons = kButtonY;
  EXPECT_EQ(makeRemoteSample(g, mem, 2030).buttons, kBtnB);
  g.has_data = false;
  s = makeRemoteSample(g, mem, 2040);
  EXPECT_EQ(s.buttons, kBtnB);
  EXPECT_TRUE(s.accel_valid);
}

TEST(Bp32Map, NunchukReportLayout) {
  // process_drm_ke (0x32): d-pad as printed, B -> BUTTON_A, A -> BUTTON_B,
  // 1/2 on the shoulder bits, Nunchuk C/Z on X/Y (not remote buttons).
  const WiiLayout n = WiiLayout::kNunchuk;
  EXPECT_EQ(wiiButtons(kDpadUp, 0, 0, n), kBtnUp);
  EXPECT_EQ(wiiButtons(kDpadLeft, 0, 0, n), kBtnLeft);
  EXPECT_EQ(wiiButtons(0, kButtonB, 0, n), kBtnA);
  EXPECT_EQ(wiiButtons(0, kButtonA, 0, n), kBtnB);
  EXPECT_EQ(wiiButtons(0, kButtonShoulderL, 0, n), kBtnOne);
  EXPECT_EQ(wiiButtons(0, kButtonShoulderR, 0, n), kBtnTwo);
  EXPECT_EQ(wiiButtons(0, kButtonX | kButtonY, 0, n), 0);  // C, Z
  EXPECT_EQ(wiiButtons(0, 0, kMiscStart | kMiscSystem, n), kBtnPlus | kBtnHome);
  // Read as the sideways layout (the old bug), C would be A and Z the trigger.
  EXPECT_EQ(wiiButtons(0, kButtonX | kButtonY, 0), kBtnA | kBtnB);
  EXPECT_EQ(wiiButtons(0x0F, 0xFFFF, 0xFF, WiiLayout::kUndecoded), 0);
}

TEST(Bp32Map, LayoutFollowsTheReportModeInUse) {
  // Not forced (WIIARM_BP32_FORCE_ACCEL=0): what Bluepad32 chose.
  EXPECT_EQ(reportInUse(kSubtypeWiimoteHorizontal, false), kReportCore);
  EXPECT_EQ(reportInUse(kSubtypeWiimoteVertical, false), kReportCore);
  EXPECT_EQ(reportInUse(kSubtypeWiimoteAccel, false), kReportCoreAccel);
  EXPECT_EQ(reportInUse(kSubtypeWiimoteNunchuk, false), kReportCoreExt8);
  EXPECT_EQ(reportInUse(kSubtypeWiimoteNunchukAccel, false), kReportCoreAccelExt16);
  EXPECT_EQ(layoutOf(kReportCore, kSubtypeWiimoteHorizontal), WiiLayout::kSidewaysOrAccel);
  EXPECT_EQ(layoutOf(kReportCore, kSubtypeWiimoteVertical), WiiLayout::kVertical);
  EXPECT_EQ(layoutOf(kReportCoreAccel, kSubtypeWiimoteAccel), WiiLayout::kSidewaysOrAccel);
  EXPECT_EQ(layoutOf(reportInUse(kSubtypeWiimoteNunchuk, false), kSubtypeWiimoteNunchuk), WiiLayout::kNunchuk);
  EXPECT_EQ(layoutOf(kReportCoreAccelExt16, kSubtypeWiimoteNunchukAccel), WiiLayout::kUndecoded);
  // Accelerometer reports requested by the link: 0x31 whatever the subtype
  // (set_mode(ACCEL) also turns a Nunchuk or vertical remote's parser to it).
  for (int sub : {kSubtypeNone, kSubtypeWiimoteHorizontal, kSubtypeWiimoteVertical, kSubtypeWiimoteNunchuk,
                  kSubtypeWiimoteNunchukAccel}) {
    EXPECT_EQ(reportInUse(sub, true), kReportCoreAccel) << sub;
    EXPECT_EQ(layoutOf(reportInUse(sub, true), sub), WiiLayout::kSidewaysOrAccel) << sub;
  }
}

TEST(Bp32Map, SilentRemoteGetsItsReportModeRequestedAgain) {
  LinkMemory mem;
  const uint32_t connected = 1000;
  uint32_t probe = connected;  // the probe at connection
  // Never reported: counted from the connection.
  EXPECT_FALSE(reprobeDue(connected + kSilenceReprobeMs - 1, mem, connected, probe));
  EXPECT_FALSE(reprobeDue(connected + kReprobeEveryMs - 1, mem, connected, probe));
  EXPECT_TRUE(reprobeDue(connected + kReprobeEveryMs, mem, connected, probe));
  // Reporting normally: never due.
  mem.seen_data = true;
  for (uint32_t t = 2000; t < 10000; t += 10) {
    mem.last_report_ms = t;
    EXPECT_FALSE(reprobeDue(t, mem, connected, probe));
  }
  // Goes silent at 10000 (an extension plugged in): due after the silence,
  // then at most once per kReprobeEveryMs while it stays silent.
  mem.last_report_ms = 10000;
  EXPECT_FALSE(reprobeDue(10000 + kSilenceReprobeMs - 1, mem, connected, probe));
  EXPECT_TRUE(reprobeDue(10000 + kSilenceReprobeMs, mem, connected, probe));
  probe = 10000 + kSilenceReprobeMs;
  EXPECT_FALSE(reprobeDue(probe + kReprobeEveryMs - 1, mem, connected, probe));
  EXPECT_TRUE(reprobeDue(probe + kReprobeEveryMs, mem, connected, probe));
  // Wrap-safe across the 32-bit millisecond clock.
  LinkMemory w;
  w.seen_data = true;
  w.last_report_ms = 0xFFFFFF00u;
  EXPECT_TRUE(reprobeDue(0x00000200u, w, 0, 0xFFFFFE00u));
  EXPECT_FALSE(reprobeDue(0xFFFFFF10u, w, 0, 0xFFFFFE00u));
}
