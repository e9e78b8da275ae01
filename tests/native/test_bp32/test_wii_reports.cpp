// The Wii reports Bluepad32 4.2.0 does not handle (wii_reports.h), checked on
// wiibrew's byte layouts: 0x32/0x35 with a Nunchuk decoded into Bluepad32's
// 0x32 field layout, and the extension port's hot-plug handshake.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "wiiarm/wii_reports.h"

using namespace wiiarm;
using namespace wiiarm::bp32;

namespace {

using Bytes = std::vector<uint8_t>;

// Nunchuk extension bytes, unencrypted: stick, accelerometer, buttons
// (active low: bit 0 Z, bit 1 C).
Bytes nunchuk(int sx, int sy, bool c, bool z) {
  return {uint8_t(0x80 + sx), uint8_t(0x80 + sy), 0x80, 0x80, 0x80, uint8_t(0xFC | (c ? 0 : 2) | (z ? 0 : 1))};
}

Bytes report32(uint8_t b0, uint8_t b1, const Bytes& ext) {
  Bytes r = {0x32, b0, b1};
  r.insert(r.end(), ext.begin(), ext.end());
  r.resize(11, 0);
  return r;
}

Bytes report35(uint8_t b0, uint8_t b1, uint8_t ax, uint8_t ay, uint8_t az, const Bytes& ext) {
  Bytes r = {0x35, b0, b1, ax, ay, az};
  r.insert(r.end(), ext.begin(), ext.end());
  r.resize(22, 0);
  return r;
}

Bytes status(bool extension) { return {0x20, 0x00, 0x00, uint8_t(extension ? 0x02 : 0x00), 0x00, 0x00, 0xC0}; }
Bytes ack(uint8_t output, uint8_t error) { return {0x22, 0x00, 0x00, output, error}; }
Bytes readReply(uint8_t id4, uint8_t id5, uint8_t error = 0) {
  Bytes r = {0x21, 0x00, 0x00, uint8_t(0x50 | error), 0x00, 0xFA, 0x00, 0x00, 0xA4, 0x20, id4, id5};
  r.resize(22, 0);
  return r;
}

TEST(WiiReports, AccelerometerAsProcessDrmKaReadsIt) {
  // Bluepad32's own example report "31 20 60 82 7F 99".
  const Bytes r = {0x31, 0x20, 0x60, 0x82, 0x7F, 0x99};
  int32_t a[3];
  decodeAccel(r.data(), a);
  EXPECT_EQ(a[0], ((0x82 << 2) | 1) - 0x200);
  EXPECT_EQ(a[1], ((0x7F << 2) | 2) - 0x200);
  EXPECT_EQ(a[2], ((0x99 << 2) | 2) - 0x200);
}

TEST(WiiReports, NunchukReportsDecodeIntoTheLayoutOf0x32) {
  WiiGamepadFields g;
  // Up on the d-pad (byte 0, 0x08), A (byte 1, 0x08); stick right 50, down 30; C held.
  ASSERT_TRUE(decodeNunchukReport(report32(0x08, 0x08, nunchuk(50, -30, true, false)).data(), 11, g));
  EXPECT_EQ(wiiButtons(g.dpad, g.buttons, g.misc, WiiLayout::kNunchuk), kBtnUp | kBtnA);
  EXPECT_EQ(g.buttons & (kButtonX | kButtonY), kButtonX);  // C
  EXPECT_EQ(g.axis_rx, 200);
  EXPECT_EQ(g.axis_ry, 120);  // down positive, as Bluepad32's own 0x32 decoding
  EXPECT_EQ(g.accel[0], 0);   // 0x32 has no remote accelerometer

  // 0x35: the same plus the accelerometer; 1, 2, B, Home, Minus, Plus and Z.
  ASSERT_TRUE(decodeNunchukReport(report35(0x10, 0x97, 0x80, 0x80, 0x99, nunchuk(0, 100, false, true)).data(), 22, g));
  EXPECT_EQ(wiiButtons(g.dpad, g.buttons, g.misc, WiiLayout::kNunchuk),
            kBtnPlus | kBtnOne | kBtnTwo | kBtnB | kBtnMinus | kBtnHome);
  EXPECT_EQ(g.buttons & (kButtonX | kButtonY), kButtonY);  // Z
  EXPECT_EQ(g.axis_ry, -400);                              // up
  EXPECT_EQ(g.accel[2], (0x99 << 2) - 0x200);
  // What the link makes of it.
  GamepadSnapshot snap;
  snap.connected = snap.has_data = true;
  snap.dpad = g.dpad;
  snap.buttons = g.buttons;
  snap.misc = g.misc;
  snap.axis_rx = g.axis_rx;
  snap.axis_ry = g.axis_ry;
  for (int i = 0; i < 3; ++i) snap.accel[i] = g.accel[i];
  LinkMemory mem;
  const InputSample s = makeRemoteSample(snap, mem, 10, layoutWithFilter(kReportCoreAccelExt16, 0));
  EXPECT_EQ(s.device, InputDevice::kWiiNunchuk);
  EXPECT_EQ(s.buttons & (kBtnC | kBtnZ), kBtnZ);
  EXPECT_EQ(s.axes[kAxisLY], 400);  // up is + in the sample
  EXPECT_EQ(s.axes[kAxisLX], 0);
  EXPECT_TRUE(s.accel_valid);
  // Too short or another report: not decoded.
  EXPECT_FALSE(decodeNunchukReport(report32(0, 0, nunchuk(0, 0, false, false)).data(), 8, g));
  const Bytes r31 = {0x31, 0, 0, 0x80, 0x80, 0x80};
  EXPECT_FALSE(decodeNunchukReport(r31.data(), r31.size(), g));
}

TEST(WiiReports, OutputReportsFollowWiibrew) {
  const WiiOutReport m = dataModeReport(0x35);
  EXPECT_EQ(Bytes(m.bytes, m.bytes + m.len), (Bytes{0xA2, 0x12, 0x04, 0x35}));
  const WiiOutReport w = writeRegisterReport(0xA400F0, 0x55);
  ASSERT_EQ(w.len, 23);
  EXPECT_EQ(Bytes(w.bytes, w.bytes + 8), (Bytes{0xA2, 0x16, 0x04, 0xA4, 0x00, 0xF0, 0x01, 0x55}));
  const WiiOutReport rd = readRegisterReport(0xA400FA, 6);
  EXPECT_EQ(Bytes(rd.bytes, rd.bytes + rd.len), (Bytes{0xA2, 0x17, 0x04, 0xA4, 0x00, 0xFA, 0x00, 0x06}));
}

struct Port {
  WiiExtensionPort port;
  WiiGamepadFields fields;
  WiiOutReport sent;
  uint32_t now = 1000;
  WiiVerdict feed(const Bytes& r) {
    now += 10;
    return port.onReport(r.data(), r.size(), now, fields, &sent);
  }
  Bytes out() const { return Bytes(sent.bytes, sent.bytes + sent.len); }
};

TEST(WiiExtensionPort, NunchukPluggedInRunsTheHandshakeThenAsksForAccelAndExtension) {
  Port p;
  p.port.begin(false, true);
  EXPECT_EQ(p.port.reportMode(), kReportCoreAccel);
  EXPECT_EQ(p.feed({0x31, 0, 0, 0x80, 0x80, 0x99}), WiiVerdict::kForward);  // Bluepad32 decodes 0x31
  EXPECT_EQ(p.sent.len, 0);
  EXPECT_EQ(p.feed(status(true)), WiiVerdict::kStatus);
  const WiiOutReport init = writeRegisterReport(kRegExtInit1, 0x55);
  EXPECT_EQ(p.out(), Bytes(init.bytes, init.bytes + init.len));
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kHandshake);
  EXPECT_EQ(p.feed(ack(kOutWriteMemory, 0)), WiiVerdict::kConsumed);
  EXPECT_EQ(p.out()[5], 0xFB);  // encryption off
  EXPECT_EQ(p.out()[7], 0x00);
  EXPECT_EQ(p.feed(ack(kOutWriteMemory, 0)), WiiVerdict::kConsumed);
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x17, 0x04, 0xA4, 0x00, 0xFA, 0x00, 0x06}));
  EXPECT_EQ(p.feed(readReply(0x00, 0x00)), WiiVerdict::kConsumed);
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kNunchuk);
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x12, 0x04, 0x35}));
  EXPECT_EQ(p.feed(report35(0, 0, 0x80, 0x80, 0x99, nunchuk(10, 0, false, false))), WiiVerdict::kDecoded);
  EXPECT_EQ(p.fields.axis_rx, 40);
  // Pulled out: back to the remote's own reports at once.
  EXPECT_EQ(p.feed(status(false)), WiiVerdict::kStatus);
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x12, 0x04, 0x31}));
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kNone);
  EXPECT_EQ(p.feed(report32(0, 0, nunchuk(0, 0, false, false))), WiiVerdict::kForward);
}

TEST(WiiExtensionPort, WithoutAccelerometerTheNunchukModeIs0x32) {
  Port p;
  p.port.begin(false, false);
  p.feed(status(true));
  p.feed(ack(kOutWriteMemory, 0));
  p.feed(ack(kOutWriteMemory, 0));
  p.feed(readReply(0x00, 0x00));
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x12, 0x04, 0x32}));
  EXPECT_EQ(p.feed(report32(0, 0, nunchuk(0, 0, false, false))), WiiVerdict::kDecoded);
}

TEST(WiiExtensionPort, ANunchukAtConnectionIsDecodedFromTheStart) {
  Port p;
  p.port.begin(true, true);
  EXPECT_EQ(p.port.reportMode(), kReportCoreAccelExt16);
  EXPECT_EQ(p.feed(report32(0, 0, nunchuk(0, 0, false, false))), WiiVerdict::kDecoded);
  EXPECT_EQ(p.feed(report35(0, 0, 0x80, 0x80, 0x80, nunchuk(0, 0, false, false))), WiiVerdict::kDecoded);
  // A status report that changes nothing still stops the data: ask again.
  EXPECT_EQ(p.feed(status(true)), WiiVerdict::kStatus);
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x12, 0x04, 0x35}));
}

TEST(WiiExtensionPort, AnotherExtensionOrAFailedStepLeavesTheRemoteReporting) {
  Port p;
  p.port.begin(false, true);
  p.feed(status(true));
  p.feed(ack(kOutWriteMemory, 0));
  p.feed(ack(kOutWriteMemory, 0));
  EXPECT_EQ(p.feed(readReply(0x01, 0x01)), WiiVerdict::kConsumed);  // a Classic Controller
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kOther);
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x12, 0x04, 0x31}));
  EXPECT_EQ(p.feed(report32(0, 0, nunchuk(0, 0, false, false))), WiiVerdict::kForward);

  Port q;
  q.port.begin(false, true);
  q.feed(status(true));
  EXPECT_EQ(q.feed(ack(kOutWriteMemory, 0x07)), WiiVerdict::kConsumed);  // write refused
  EXPECT_EQ(q.port.extension(), WiiExtensionPort::Ext::kOther);
  EXPECT_EQ(q.out(), (Bytes{0xA2, 0x12, 0x04, 0x31}));

  Port r;
  r.port.begin(false, true);
  r.feed(status(true));
  r.feed(ack(kOutWriteMemory, 0));
  r.feed(ack(kOutWriteMemory, 0));
  EXPECT_EQ(r.feed(readReply(0x00, 0x00, 0x08)), WiiVerdict::kConsumed);  // read error
  EXPECT_EQ(r.port.extension(), WiiExtensionPort::Ext::kOther);
}

// Bluepad32's process_req_return() restarts its whole set-up on an error
// ack to a memory write (and asks for its own on-change mode again), and
// every report it is given reaches the Arduino side as data: once the
// filter is installed no ack and no memory reply goes to it, ours or not.
TEST(WiiExtensionPort, AcksAndRepliesNeverReachBluepad32) {
  Port p;
  p.port.begin(false, true);
  EXPECT_EQ(p.feed(ack(kOutWriteMemory, 0)), WiiVerdict::kConsumed);     // no handshake running
  EXPECT_EQ(p.feed(ack(kOutWriteMemory, 0x07)), WiiVerdict::kConsumed);  // an error ack: the dangerous one
  EXPECT_EQ(p.sent.len, 0) << "a stray ack changes nothing";
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kNone);
  EXPECT_EQ(p.feed(readReply(0, 0)), WiiVerdict::kConsumed);
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kNone);
  EXPECT_EQ(p.feed({0x22, 0x00, 0x00, 0x16}), WiiVerdict::kConsumed);  // too short to read its error
  EXPECT_EQ(p.feed({0x22}), WiiVerdict::kConsumed);
  p.feed(status(true));
  EXPECT_EQ(p.feed(ack(0x11, 0)), WiiVerdict::kConsumed);  // an LED report's ack: not our step
  EXPECT_EQ(p.sent.len, 0);
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kHandshake);
  EXPECT_EQ(p.feed({}), WiiVerdict::kForward);

  // A late error ack of a step already retried and completed.
  Port q;
  q.port.begin(false, true);
  q.feed(status(true));
  q.feed(ack(kOutWriteMemory, 0));
  q.feed(ack(kOutWriteMemory, 0));
  q.feed(readReply(0x00, 0x00));
  ASSERT_EQ(q.port.extension(), WiiExtensionPort::Ext::kNunchuk);
  EXPECT_EQ(q.feed(ack(kOutWriteMemory, 0x07)), WiiVerdict::kConsumed);
  EXPECT_EQ(q.port.extension(), WiiExtensionPort::Ext::kNunchuk);
  EXPECT_EQ(q.sent.len, 0);
}

// Every data-mode request asks for continuous reporting (bit 0x04): with
// on-change reporting a remote lying still sends nothing and the arm takes
// it for lost.
TEST(WiiReports, EveryDataModeRequestIsContinuous) {
  for (uint8_t mode : {kReportCore, kReportCoreAccel, kReportCoreExt8, kReportCoreAccelExt16}) {
    const WiiOutReport m = dataModeReport(mode);
    ASSERT_EQ(m.len, 4);
    EXPECT_EQ(m.bytes[1], kOutDataMode);
    EXPECT_EQ(m.bytes[2] & kDataModeContinuous, kDataModeContinuous) << int(mode);
    EXPECT_EQ(m.bytes[2] & 0x01, 0) << "no rumble bit";
    EXPECT_EQ(m.bytes[3], mode);
  }
}

TEST(WiiExtensionPort, ALostReplyIsRetriedThenGivenUp) {
  Port p;
  p.port.begin(false, true);
  p.feed(status(true));
  p.port.onSilence(p.now + WiiExtensionPort::kRetryMs - 1, &p.sent);
  EXPECT_EQ(p.sent.len, 0) << "not yet";
  uint32_t t = p.now;
  for (int i = 1; i < WiiExtensionPort::kMaxTries; ++i) {
    t += WiiExtensionPort::kRetryMs;
    p.port.onSilence(t, &p.sent);
    EXPECT_EQ(p.out()[1], kOutWriteMemory) << "try " << i;
    EXPECT_EQ(p.out()[5], 0xF0);
  }
  t += WiiExtensionPort::kRetryMs;
  p.port.onSilence(t, &p.sent);
  EXPECT_EQ(p.port.extension(), WiiExtensionPort::Ext::kOther);
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x12, 0x04, 0x31}));
  // Silent without a handshake: the mode of what is plugged in, again.
  p.port.onSilence(t + 5000, &p.sent);
  EXPECT_EQ(p.out(), (Bytes{0xA2, 0x12, 0x04, 0x31}));
}

TEST(WiiExtensionPort, GarbageNeverCrashesAndStaysInRange) {
  uint32_t rng = 7;
  auto next = [&rng] {
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
  };
  Port p;
  p.port.begin(false, true);
  int mode_requests = 0;
  const uint8_t ids[] = {0x20, 0x21, 0x22, 0x30, 0x31, 0x32, 0x35, 0x3D};
  for (int i = 0; i < 50000; ++i) {
    Bytes r(next() % 24);
    for (auto& b : r) b = uint8_t(next());
    if (!r.empty()) r[0] = ids[next() % 8];
    if (p.feed(r) == WiiVerdict::kDecoded) {
      ASSERT_LE(std::abs(p.fields.axis_rx), 512);
      ASSERT_LE(std::abs(p.fields.axis_ry), 512);
      for (int a : p.fields.accel) ASSERT_LE(std::abs(a), 512);
    }
    ASSERT_LE(p.sent.len, 23);
    if (p.sent.len > 0 && p.sent.bytes[1] == kOutDataMode) {
      ASSERT_EQ(p.sent.bytes[2], kDataModeContinuous) << "report " << i;
      ++mode_requests;
    }
    if (r.size() >= 1 && (r[0] == kReportAck || r[0] == kReportReadData)) {
      ASSERT_EQ(p.feed(r), WiiVerdict::kConsumed) << "report " << i;
    }
    if (i % 97 == 0) {
      p.port.onSilence(p.now + 1000, &p.sent);
      if (p.sent.len > 0 && p.sent.bytes[1] == kOutDataMode) ASSERT_EQ(p.sent.bytes[2], kDataModeContinuous);
    }
  }
  EXPECT_GT(mode_requests, 100);
}

}  // namespace
