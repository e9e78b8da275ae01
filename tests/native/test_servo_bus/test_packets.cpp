// Golden packets, sign encodings and round trips of the servo_bus encoders.
// Dynamixel packets: the ROBOTIS e-Manual "DYNAMIXEL Protocol 2.0" examples
// (Ping ID 1, Read Present_Position, Write Goal_Position 512, Sync Read and
// Sync Write of ids 1 and 2, the XM430's ping status). Feetech: the
// checksum rule of scservo_sdk / SCServo_Linux worked by hand.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "wiiarm/bus_packets.h"
#include "wiiarm/bus_reply_parser.h"

using namespace wiiarm::servo_bus;
using Bytes = std::vector<uint8_t>;

namespace {
Bytes take(const uint8_t* p, size_t n) { return Bytes(p, p + n); }
uint8_t buf[512];
}  // namespace

TEST(DxlGolden, PingReadWriteFromTheEManual) {
  EXPECT_EQ(take(buf, encodePing(Family::kDxl2, 1, buf, sizeof buf)),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E}));
  EXPECT_EQ(take(buf, encodeRead(Family::kDxl2, 1, 132, 4, buf, sizeof buf)),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15}));
  const uint8_t goal[4] = {0x00, 0x02, 0x00, 0x00};
  EXPECT_EQ(take(buf, encodeWrite(Family::kDxl2, 1, 116, goal, 4, buf, sizeof buf)),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x03, 0x74, 0x00, 0x00, 0x02, 0x00, 0x00, 0xCA, 0x89}));
  const uint8_t status[3] = {0x06, 0x04, 0x26};
  EXPECT_EQ(take(buf, encodeStatus(Family::kDxl2, 1, 0, status, 3, buf, sizeof buf)),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D}));
}

TEST(DxlGolden, SyncReadAndSyncWriteFromTheEManual) {
  const uint8_t ids[2] = {1, 2};
  EXPECT_EQ(take(buf, encodeSyncRead(Family::kDxl2, 132, 4, ids, 2, buf, sizeof buf)),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82, 0x84, 0x00, 0x04, 0x00, 0x01, 0x02, 0xCE, 0xFA}));
  const uint8_t data[8] = {0x96, 0, 0, 0, 0xAA, 0, 0, 0};
  EXPECT_EQ(take(buf, encodeSyncWrite(Family::kDxl2, 116, 4, ids, data, 2, buf, sizeof buf)),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x11, 0x00, 0x83, 0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00,
                   0x00, 0x00, 0x02, 0xAA, 0x00, 0x00, 0x00, 0x82, 0x87}));
}

TEST(DxlStuffing, FfFfFdInThePayloadGetsAnFdAndLenCountsIt) {
  const uint8_t data[4] = {0xFF, 0xFF, 0xFD, 0x01};
  const size_t n = encodeWrite(Family::kDxl2, 1, 116, data, 4, buf, sizeof buf);
  ASSERT_EQ(n, 17u);  // 16 + the stuffed FD
  EXPECT_EQ(buf[5], 0x0A);  // LEN = 3 + 2 (address) + 5
  EXPECT_EQ(take(buf + 10, 5), (Bytes{0xFF, 0xFF, 0xFD, 0xFD, 0x01}));
  const uint16_t crc = dxlCrc(0, buf, n - 2);
  EXPECT_EQ(buf[n - 2], crc & 0xFF);
  EXPECT_EQ(buf[n - 1], crc >> 8);
}

TEST(StsGolden, ChecksumIsTheInvertedLowByteOfTheSum) {
  EXPECT_EQ(take(buf, encodePing(Family::kSts, 1, buf, sizeof buf)), (Bytes{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}));
  // Read Present_Position (56, 2 bytes) of id 1: ~(1 + 4 + 2 + 0x38 + 2) = 0xBE.
  EXPECT_EQ(take(buf, encodeRead(Family::kSts, 1, 56, 2, buf, sizeof buf)),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x38, 0x02, 0xBE}));
  // Sync write of Goal_Position 2048 to ids 1 and 2: LEN = (2 + 1) * 2 + 4.
  const uint8_t ids[2] = {1, 2};
  const uint8_t data[4] = {0x00, 0x08, 0x00, 0x08};
  const size_t n = encodeSyncWrite(Family::kSts, 42, 2, ids, data, 2, buf, sizeof buf);
  EXPECT_EQ(take(buf, n), (Bytes{0xFF, 0xFF, 0xFE, 0x0A, 0x83, 0x2A, 0x02, 0x01, 0x00, 0x08, 0x02, 0x00, 0x08, 0x35}));
}

TEST(Registers, StsSignMagnitudeAndDxlTwosComplement) {
  uint8_t b[4];
  const Register& pos = reg(Family::kSts, Reg::kGoalPosition);
  ASSERT_TRUE(encodeValue(pos, -100, b));
  EXPECT_EQ(b[0], 100);
  EXPECT_EQ(b[1], 0x80);  // bit 15
  EXPECT_EQ(decodeValue(pos, b), -100);
  const Register& load = reg(Family::kSts, Reg::kPresentLoad);
  ASSERT_TRUE(encodeValue(load, -5, b));
  EXPECT_EQ(b[1], 0x04);  // bit 10
  EXPECT_EQ(decodeValue(load, b), -5);
  EXPECT_FALSE(encodeValue(load, 1024, b));  // does not fit below the sign bit
  const Register& offset = reg(Family::kSts, Reg::kHomingOffset);
  ASSERT_TRUE(encodeValue(offset, -1, b));
  EXPECT_EQ(b[1], 0x08);  // bit 11
  const Register& dpos = reg(Family::kDxl2, Reg::kPresentPosition);
  ASSERT_TRUE(encodeValue(dpos, -2, b));
  EXPECT_EQ(take(b, 4), (Bytes{0xFE, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(decodeValue(reg(Family::kDxl2, Reg::kPresentLoad), b), -2);  // 2 bytes: 0xFFFE
  EXPECT_FALSE(encodeValue(reg(Family::kDxl2, Reg::kTorqueEnable), 256, b));
  EXPECT_FALSE(encodeValue(reg(Family::kSts, Reg::kProfileVelocity), 1, b));  // STS has none
}

TEST(Registers, AddressesAsTheSourcesGiveThem) {
  EXPECT_EQ(reg(Family::kSts, Reg::kPresentPosition).address, 56);
  EXPECT_EQ(reg(Family::kSts, Reg::kLock).address, 55);
  EXPECT_EQ(reg(Family::kSts, Reg::kAcceleration).address, 41);
  EXPECT_EQ(reg(Family::kDxl2, Reg::kGoalPosition).address, 116);
  EXPECT_EQ(reg(Family::kDxl2, Reg::kProfileVelocity).address, 112);
  EXPECT_EQ(reg(Family::kDxl2, Reg::kTorqueEnable).address, 64);
  EXPECT_EQ(baudOfCode(Family::kSts, 4), 115200u);
  EXPECT_EQ(baudOfCode(Family::kSts, 5), 0u);  // sources disagree from 5 on
  EXPECT_EQ(baudOfCode(Family::kDxl2, 3), 1000000u);
}

TEST(GoalSyncWrite, StsWritesAccPositionTimeSpeedFrom41) {
  const GoalCommand g[2] = {{1, 2048, 1000, 5000}, {2, -10, 0, 0}};
  const size_t n = encodeGoalSyncWrite(Family::kSts, g, 2, buf, sizeof buf);
  ASSERT_EQ(n, 8u + 2u * 8u);
  EXPECT_EQ(buf[5], 41);
  EXPECT_EQ(buf[6], 7);
  EXPECT_EQ(take(buf + 7, 8), (Bytes{1, 50, 0x00, 0x08, 0, 0, 0xE8, 0x03}));
  // A zero speed or acceleration would mean "the servo's maximum": one unit instead.
  EXPECT_EQ(take(buf + 15, 8), (Bytes{2, 1, 10, 0x80, 0, 0, 1, 0}));
}

TEST(GoalSyncWrite, DxlWritesProfilesAndGoalFrom108RoundedUp) {
  const GoalCommand g[1] = {{3, 1000, 100, 300}};
  const size_t n = encodeGoalSyncWrite(Family::kDxl2, g, 1, buf, sizeof buf);
  ASSERT_EQ(n, 14u + 13u);
  EXPECT_EQ(buf[8] | (buf[9] << 8), 108);
  EXPECT_EQ(buf[12], 3);
  // 300 steps/s^2 / 244.1 -> 2; 100 steps/s / 15.63 -> 7 (6.4 rounded up).
  EXPECT_EQ(take(buf + 13, 12), (Bytes{2, 0, 0, 0, 7, 0, 0, 0, 0xE8, 0x03, 0, 0}));
  EXPECT_EQ(stepsPerSecond(3.14159265f, 4096), 2048u);
  EXPECT_EQ(stepsPerSecond(-1.f, 4096), 1u);
}

TEST(Encoders, RefuseWhatDoesNotFitAndWriteNothingPastCap) {
  for (int f = 0; f < kFamilyCount; ++f) {
    const Family fam = static_cast<Family>(f);
    const size_t full = encodeRead(fam, 1, 56, 2, buf, sizeof buf);
    for (size_t cap = 0; cap < full; ++cap) {
      uint8_t small[32];
      memset(small, 0xA5, sizeof small);
      EXPECT_EQ(encodeRead(fam, 1, 56, 2, small, cap), 0u);
      for (size_t i = cap; i < sizeof small; ++i) ASSERT_EQ(small[i], 0xA5) << cap;
    }
  }
  EXPECT_EQ(encodeRead(Family::kSts, 1, 300, 2, buf, sizeof buf), 0u);  // STS address is one byte
  const uint8_t bad_id[1] = {0xFE};
  EXPECT_EQ(encodeSyncRead(Family::kSts, 56, 2, bad_id, 1, buf, sizeof buf), 0u);
}
