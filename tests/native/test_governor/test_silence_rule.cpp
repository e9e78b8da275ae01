// Hold on silence, whatever is held (silence_rule.h): one rule for every
// device. A device that streams (Wii Remote in accelerometer mode, with a
// Nunchuk, every gamepad) and is silent past in.timeout while any control
// is held has lost its input; a button-only Wii Remote holding a button has
// not (it reports on change only).
#include <gtest/gtest.h>

#include <cmath>

#include "../test_input/input_rig.h"
#include "wiiarm/device_mapping.h"
#include "wiiarm/silence_rule.h"

namespace wiiarm {
namespace {

using test::axisAt;

constexpr uint16_t kTimeout = 300;

InputSample sampleOf(InputDevice d, bool accel) {
  InputSample s;
  s.connected = true;
  s.fresh = true;
  s.device = d;
  s.accel_valid = accel;
  s.accel[2] = 100;
  s.last_report_ms = 1000;
  return s;
}

int buttonCount(InputDevice d) { return d == InputDevice::kGamepad ? kPadButtonCount : kWiiButtonCount; }

TEST(SilenceRule, WiiRemoteLinkStates) {
  InputSample s = sampleOf(InputDevice::kWiiRemote, true);
  EXPECT_EQ(inputLink(s, 1300, kTimeout), LinkState::kOk);
  EXPECT_EQ(inputLink(s, 1301, kTimeout), LinkState::kInputLost);  // accelerometer mode reports continuously
  InputSample buttons_only = s;
  buttons_only.accel_valid = false;
  buttons_only.buttons = kBtnUp;  // a held button is no loss: this remote reports on change only
  EXPECT_EQ(inputLink(buttons_only, 61000, kTimeout), LinkState::kOk);
  InputSample gone = s;
  gone.connected = false;
  EXPECT_EQ(inputLink(gone, 1000, kTimeout), LinkState::kDisconnected);
  InputSample nameless = s;
  nameless.device = InputDevice::kNone;  // connected but naming no device: nothing to map
  EXPECT_EQ(inputLink(nameless, 1000, kTimeout), LinkState::kDisconnected);
  nameless.device = static_cast<InputDevice>(77);
  EXPECT_EQ(inputLink(nameless, 1000, kTimeout), LinkState::kDisconnected);
  // A report stamped after now (clock skew) is fresh; the age wraps safely.
  InputSample future = s;
  future.last_report_ms = 0xFFFFFF00u;
  EXPECT_EQ(inputLink(future, 0xFFFFFE00u, kTimeout), LinkState::kOk);
  EXPECT_EQ(inputLink(future, 0x00000100u, kTimeout), LinkState::kInputLost);
}

TEST(SilenceRule, EveryHeldControlOfAStreamingDeviceThatFallsSilentIsLostInput) {
  // The outside pass: a gamepad with R1 held went silent and the wrist drove
  // on to its limit; a d-pad held under orientation hold kept pitching; a
  // button-mode remote with a Nunchuk and C held went silent and the tip rose.
  for (InputDevice d : {InputDevice::kGamepad, InputDevice::kWiiNunchuk}) {
    for (bool accel : {false, true}) {
      if (d == InputDevice::kGamepad && accel) continue;
      for (int bit = 0; bit < buttonCount(d); ++bit) {
        InputSample s = sampleOf(d, accel);
        s.buttons = 1u << bit;
        EXPECT_EQ(inputLink(s, 1300, kTimeout), LinkState::kOk) << inputDeviceName(d) << " bit " << bit;
        EXPECT_EQ(inputLink(s, 1301, kTimeout), LinkState::kInputLost) << inputDeviceName(d) << " bit " << bit;
      }
    }
  }
}

TEST(SilenceRule, HeldSticksAndTriggersThatFallSilentAreLostInput) {
  for (int a = 0; a < kInputAxes; ++a) {
    InputSample s = sampleOf(InputDevice::kGamepad, false);
    s.axes[a] = axisAt(a >= kAxisL2 ? 0.5f : -0.6f);
    EXPECT_EQ(inputLink(s, 1301, kTimeout), LinkState::kInputLost) << "axis " << a;
  }
  InputSample n = sampleOf(InputDevice::kWiiNunchuk, false);  // Bluepad32's report 0x32: no accelerometer
  n.axes[kAxisLY] = axisAt(0.5f);
  EXPECT_EQ(inputLink(n, 1301, kTimeout), LinkState::kInputLost);
}

TEST(SilenceRule, NothingHeldOnAQuietDeviceIsNoLoss) {
  // Pads that report on change (Xbox over BLE) lie still for minutes; a worn
  // pad's sticks drift within the dead zone: neither moves the arm.
  for (InputDevice d : {InputDevice::kGamepad, InputDevice::kWiiNunchuk}) {
    InputSample s = sampleOf(d, false);
    for (int i = 0; i < 200; ++i) {
      const float w = 0.14f * std::sin(0.37f * float(i));
      for (int a = 0; a < kInputAxes; ++a) s.axes[a] = axisAt(a >= kAxisL2 ? std::fabs(w) * 0.3f : w);
      EXPECT_FALSE(expectsReports(s)) << inputDeviceName(d) << " " << i;
      EXPECT_EQ(inputLink(s, 61000, kTimeout), LinkState::kOk);
    }
  }
  // A button-only Wii Remote holding every button: still no loss.
  InputSample r = sampleOf(InputDevice::kWiiRemote, false);
  r.buttons = (1u << kWiiButtonCount) - 1u;
  EXPECT_EQ(inputLink(r, 61000, kTimeout), LinkState::kOk);
}

TEST(SilenceRule, EveryStreamingDeviceOfTheTableSaysSo) {
  // The fact lives in the device table: a device added there says whether it streams.
  size_t n = 0;
  const DeviceMapping* const* all = deviceMappings(&n);
  ASSERT_GT(n, 0u);
  for (size_t i = 0; i < n; ++i) {
    const DeviceMapping& m = *all[i];
    EXPECT_EQ(m.streams, m.device != InputDevice::kWiiRemote) << m.title;
  }
}

}  // namespace
}  // namespace wiiarm
