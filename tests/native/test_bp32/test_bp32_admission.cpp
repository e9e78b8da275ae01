// Which controllers the link takes and when it can tell (bluepad32_admission.h):
// the model at the connection, the class only after the first report.
#include <gtest/gtest.h>

#include <cstdint>

#include "wiiarm/bluepad32_admission.h"

using namespace wiiarm::bp32;

namespace {

// Bluepad32 calls the connect callback with the class of whatever the slot
// held before (0 on a fresh slot) and fills it in with the first report.
TEST(Bp32Admission, AGamepadReadyBeforeItsFirstReportIsTaken) {
  for (int model : {kModelPS4, kModelPS5, kModelSwitchPro, kModelXBoxOne}) {
    DeviceAdmission a;
    ASSERT_TRUE(a.connect(model)) << model;
    EXPECT_TRUE(a.gamepad());
    // Polls before the first report: the class is still NONE.
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(a.keep(false, kClassNone)) << model;
    EXPECT_FALSE(a.confirmed());
    EXPECT_TRUE(a.keep(true, kClassGamepad));
    EXPECT_TRUE(a.confirmed());
    EXPECT_TRUE(a.keep(false, kClassGamepad));
    EXPECT_TRUE(a.keep(true, kClassGamepad));
  }
}

TEST(Bp32Admission, AStaleClassFromThePreviousConnectionIsNotLookedAt) {
  // A Balance Board used the slot before; a Wii Remote connects there.
  DeviceAdmission a;
  ASSERT_TRUE(a.connect(kModelWii));
  EXPECT_EQ(a.kind(), DeviceKind::kWiiRemote);
  EXPECT_TRUE(a.keep(false, kClassBalanceBoard));
  EXPECT_TRUE(a.keep(true, kClassGamepad));  // its own first report
  EXPECT_TRUE(a.confirmed());
  // A mouse used the slot before; a DualShock 4 connects there.
  DeviceAdmission b;
  ASSERT_TRUE(b.connect(kModelPS4));
  EXPECT_TRUE(b.keep(false, kClassMouse));
  EXPECT_TRUE(b.keep(true, kClassGamepad));
}

TEST(Bp32Admission, TheFirstReportsClassDecides) {
  DeviceAdmission board;  // a Wii Balance Board: a Wii model
  ASSERT_TRUE(board.connect(kModelWii));
  EXPECT_TRUE(board.keep(false, kClassNone));
  EXPECT_FALSE(board.keep(true, kClassBalanceBoard));
  EXPECT_FALSE(board.keep(false, kClassGamepad)) << "once refused, it stays refused";
  EXPECT_FALSE(board.confirmed());
  for (int klass : {kClassNone, kClassMouse, kClassKeyboard, kClassBalanceBoard, 7}) {
    DeviceAdmission a;
    ASSERT_TRUE(a.connect(kModelPS5));
    EXPECT_FALSE(a.keep(true, klass)) << klass;
  }
}

TEST(Bp32Admission, OtherModelsAreRefusedAtTheConnection) {
  for (int model : {0, 33, 39, 40, 53, -1}) {
    DeviceAdmission a;
    EXPECT_FALSE(a.connect(model)) << model;
    EXPECT_FALSE(a.keep(true, kClassGamepad));
  }
}

TEST(Bp32Admission, EachConnectionStartsAfresh) {
  DeviceAdmission a;
  ASSERT_TRUE(a.connect(kModelWii));
  EXPECT_FALSE(a.keep(true, kClassBalanceBoard));
  a.disconnect();
  EXPECT_FALSE(a.keep(false, kClassNone));
  ASSERT_TRUE(a.connect(kModelPS4));  // the next connection, on a slot whose class is BALANCE_BOARD
  EXPECT_TRUE(a.keep(false, kClassBalanceBoard));
  EXPECT_TRUE(a.keep(true, kClassGamepad));
}

// Random polls: whatever the order of connects, data and classes, a device
// is kept exactly when its model is taken and the class of the first report
// of its connection is GAMEPAD (nothing before that report counts).
TEST(Bp32Admission, RandomSessionsFollowTheRule) {
  uint32_t rng = 12345;
  auto next = [&rng] {
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
  };
  const int models[] = {kModelWii, kModelPS4, kModelPS5, kModelSwitchPro, kModelXBoxOne, 0, 33, 40};
  for (int session = 0; session < 2000; ++session) {
    DeviceAdmission a;
    const int model = models[next() % 8];
    const bool taken = a.connect(model);
    ASSERT_EQ(taken, kindOfModel(model) != DeviceKind::kRefused);
    bool seen = false, fits = taken;
    for (int poll = 0; poll < 20; ++poll) {
      const bool has_data = next() % 3 == 0;
      const int klass = next() % 4 == 0 ? int(next() % 5) : kClassGamepad;
      if (has_data && !seen) {
        seen = true;
        fits = fits && klass == kClassGamepad;
      }
      ASSERT_EQ(a.keep(has_data, klass), fits) << "session " << session << " poll " << poll;
      ASSERT_EQ(a.confirmed(), seen && fits);
    }
  }
}

}  // namespace
