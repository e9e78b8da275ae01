// Bluepad32's view of a standard gamepad -> InputSample (bluepad32_gamepad_map.h).
#include <gtest/gtest.h>

#include "wiiarm/bluepad32_gamepad_map.h"

using namespace wiiarm;
using namespace wiiarm::bp32;

namespace {

GamepadSnapshot pad(int model = kModelPS4) {
  GamepadSnapshot g;
  g.connected = true;
  g.has_data = true;
  g.model = model;
  return g;
}

TEST(Bp32Gamepad, ButtonsByPosition) {
  EXPECT_EQ(padButtons(kDpadUp | kDpadLeft, 0, 0), kPadUp | kPadLeft);
  EXPECT_EQ(padButtons(kDpadDown | kDpadRight, 0, 0), kPadDown | kPadRight);
  EXPECT_EQ(padButtons(0, kButtonA, 0), kPadSouth);
  EXPECT_EQ(padButtons(0, kButtonB, 0), kPadEast);
  EXPECT_EQ(padButtons(0, kButtonX, 0), kPadWest);
  EXPECT_EQ(padButtons(0, kButtonY, 0), kPadNorth);
  EXPECT_EQ(padButtons(0, kButtonShoulderL | kButtonShoulderR, 0), kPadL1 | kPadR1);
  EXPECT_EQ(padButtons(0, kButtonThumbL | kButtonThumbR, 0), kPadL3 | kPadR3);
  EXPECT_EQ(padButtons(0, 0, kMiscSelect | kMiscStart | kMiscSystem | kMiscCapture),
            kPadSelect | kPadStart | kPadSystem | kPadCapture);
  // The digital trigger bits are not buttons here (the triggers are axes).
  EXPECT_EQ(padButtons(0, kButtonTriggerL | kButtonTriggerR, 0), 0u);
  EXPECT_EQ(padButtons(0xFF, 0xFFFF, 0xFFFF) & ~kInputButtonMask, 0u);
}

TEST(Bp32Gamepad, AxesAreUpPositiveAndClamped) {
  GamepadSnapshot g = pad();
  g.axis_x = 300;
  g.axis_y = -512;  // HID: pushed up
  g.axis_rx = -512;
  g.axis_ry = 511;  // pulled down
  LinkMemory mem;
  const InputSample s = makeGamepadSample(g, mem, 100);
  EXPECT_EQ(s.device, InputDevice::kGamepad);
  EXPECT_FALSE(s.accel_valid);
  EXPECT_EQ(s.axes[kAxisLX], 300);
  EXPECT_EQ(s.axes[kAxisLY], kAxisFullScale);
  EXPECT_EQ(s.axes[kAxisRX], -kAxisFullScale);
  EXPECT_EQ(s.axes[kAxisRY], -kAxisFullScale);
  EXPECT_EQ(s.last_report_ms, 100u);
}

TEST(Bp32Gamepad, AnalogTriggersAndTheSwitchProsDigitalOnes) {
  GamepadSnapshot g = pad(kModelXBoxOne);
  g.brake = 1023;
  g.throttle = 100;
  g.buttons = kButtonTriggerR;  // an Xbox pad sets it from 32/1023: not full speed
  LinkMemory mem;
  InputSample s = makeGamepadSample(g, mem, 0);
  EXPECT_EQ(s.axes[kAxisL2], kAxisFullScale);
  EXPECT_EQ(s.axes[kAxisR2], 50);
  GamepadSnapshot sw = pad(kModelSwitchPro);
  sw.buttons = kButtonTriggerL;  // ZL; brake/throttle stay 0 on this pad
  s = makeGamepadSample(sw, mem, 0);
  EXPECT_EQ(s.axes[kAxisL2], kAxisFullScale);
  EXPECT_EQ(s.axes[kAxisR2], 0);
}

TEST(Bp32Gamepad, StaleDataBeforeTheFirstReportIsIgnored) {
  GamepadSnapshot g = pad();
  g.has_data = false;
  g.buttons = kButtonA;
  g.axis_y = -512;
  LinkMemory mem;
  InputSample s = makeGamepadSample(g, mem, 10);
  EXPECT_TRUE(s.connected);
  EXPECT_EQ(s.buttons, 0u);
  EXPECT_EQ(s.axes[kAxisLY], 0);
  g.has_data = true;
  s = makeGamepadSample(g, mem, 20);
  EXPECT_EQ(s.buttons, kPadSouth);
  g.connected = false;
  s = makeGamepadSample(g, mem, 30);
  EXPECT_FALSE(s.connected);
  EXPECT_EQ(s.device, InputDevice::kNone);
  EXPECT_FALSE(mem.seen_data);
}

TEST(Bp32Gamepad, TheFourPadsAreTakenOthersNot) {
  for (int m : {kModelPS4, kModelPS5, kModelSwitchPro, kModelXBoxOne}) EXPECT_TRUE(isStandardGamepad(m)) << m;
  for (int m : {kModelWii, 0, 33, 39, 40, 53}) EXPECT_FALSE(isStandardGamepad(m)) << m;
}

TEST(Bp32Gamepad, EveryLedPatternHasItsOwnColour) {
  const uint8_t patterns[] = {0x1, 0x2, 0x8, 0x3, 0xA, 0x9, 0xB};
  for (uint8_t a : patterns)
    for (uint8_t b : patterns) {
      if (a == b) continue;
      const Rgb x = lightbarColour(a), y = lightbarColour(b);
      EXPECT_FALSE(x.r == y.r && x.g == y.g && x.b == y.b) << int(a) << " vs " << int(b);
    }
}

}  // namespace
