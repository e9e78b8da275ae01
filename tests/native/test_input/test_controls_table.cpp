// The controls tables (what the README shows per device) and the LED
// patterns: complete, distinct, and saying what the mappings do.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "wiiarm/control_mode.h"
#include "wiiarm/device_mapping.h"

namespace wiiarm {
namespace {

TEST(ControlsTable, EveryDeviceHasATableWithEachControlOnce) {
  size_t n = 0;
  const DeviceMapping* const* all = deviceMappings(&n);
  ASSERT_EQ(n, 3u);
  for (size_t d = 0; d < n; ++d) {
    const DeviceMapping& m = *all[d];
    EXPECT_EQ(deviceMapping(m.device), &m);
    ASSERT_GT(m.row_count, 8u) << m.title;
    for (size_t i = 0; i < m.row_count; ++i) {
      const ControlRow& r = m.rows[i];
      ASSERT_TRUE(r.control && r.cartesian && r.spherical && r.joint) << m.title << " row " << i;
      for (size_t j = i + 1; j < m.row_count; ++j) EXPECT_STRNE(r.control, m.rows[j].control) << m.title;
    }
  }
  EXPECT_EQ(deviceMapping(InputDevice::kNone), nullptr);
  EXPECT_EQ(deviceMapping(static_cast<InputDevice>(200)), nullptr);
}

const ControlRow* rowOf(InputDevice d, const char* control) {
  const DeviceMapping* m = deviceMapping(d);
  for (size_t i = 0; i < m->row_count; ++i)
    if (std::strcmp(m->rows[i].control, control) == 0) return &m->rows[i];
  return nullptr;
}

TEST(ControlsTable, WiiRemoteRowsAreTheOnesOfBefore) {
  const DeviceMapping* m = deviceMapping(InputDevice::kWiiRemote);
  ASSERT_EQ(m->row_count, 12u);  // the 11 of the Wii-only firmware plus the aim modifier
  EXPECT_NE(std::strstr(m->rows[0].cartesian, "z"), nullptr);  // pitch -> z
  EXPECT_NE(std::strstr(m->rows[1].cartesian, "y"), nullptr);  // roll -> y
  EXPECT_NE(std::strstr(m->rows[2].cartesian, "x"), nullptr);  // d-pad -> x
  EXPECT_STREQ(rowOf(InputDevice::kWiiRemote, "2")->cartesian, "orientation hold on / off");
  EXPECT_STREQ(rowOf(InputDevice::kWiiRemote, "2")->joint, "joint_mode[3] +");
  EXPECT_STREQ(modeName(nextMode(Mode::Joint)), "cartesian");
}

TEST(ControlsTable, OrientationHoldIsOfferedOnEveryDeviceButNotInJointMode) {
  const char* toggles[] = {"2", "2", "East (Xbox B, PlayStation Circle, Switch A)"};
  const InputDevice devices[] = {InputDevice::kWiiRemote, InputDevice::kWiiNunchuk, InputDevice::kGamepad};
  for (int i = 0; i < 3; ++i) {
    const ControlRow* r = rowOf(devices[i], toggles[i]);
    ASSERT_NE(r, nullptr) << toggles[i];
    EXPECT_STREQ(r->cartesian, "orientation hold on / off");
    EXPECT_STREQ(r->spherical, "orientation hold on / off");
    EXPECT_EQ(std::strstr(r->joint, "orientation"), nullptr);
  }
}

TEST(ControlsTable, LedPatternsAreDistinctAndAvoidLed3) {
  size_t n = 0;
  const LedRow* rows = ledRows(&n);
  ASSERT_EQ(n, 7u);
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(rows[i].mask & 0x4, 0) << rows[i].state;  // LED3 belongs to Bluepad32 in accel mode
    EXPECT_NE(rows[i].mask, 0) << rows[i].state;
    for (size_t j = i + 1; j < n; ++j) EXPECT_NE(rows[i].mask, rows[j].mask);
    // The text shows the mask: digit k lit iff bit k-1 (3 in brackets: Bluepad32's).
    const std::string t = rows[i].leds;
    EXPECT_EQ(t[0] == '1', (rows[i].mask & 0x1) != 0) << t;
    EXPECT_EQ(t[2] == '2', (rows[i].mask & 0x2) != 0) << t;
    EXPECT_EQ(t[8] == '4', (rows[i].mask & 0x8) != 0) << t;
  }
  EXPECT_EQ(modeLeds(Mode::Cartesian), 0x1);
  EXPECT_EQ(modeLeds(Mode::Spherical), 0x2);
  EXPECT_EQ(modeLeds(Mode::Joint), 0x8);
  EXPECT_EQ(modeLeds(Mode::Cartesian, true), 0x3);
  EXPECT_EQ(modeLeds(Mode::Spherical, true), 0xA);
  EXPECT_EQ(modeLeds(Mode::Joint, true), 0x8);  // joint mode has no orientation hold
  EXPECT_EQ(kLedsHold, 0xB);
  EXPECT_EQ(kLedsHoming, 0x9);
}

}  // namespace
}  // namespace wiiarm
