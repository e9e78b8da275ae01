// The reply parser in any chunking and under corruption, the simulated bus
// answering byte-exact with its timing, motion within its limits, faults.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "wiiarm/bus_link_budget.h"
#include "wiiarm/bus_packets.h"
#include "wiiarm/bus_reply_parser.h"
#include "wiiarm/bus_sim.h"

using namespace wiiarm::servo_bus;
using Bytes = std::vector<uint8_t>;

namespace {

struct Collect : StatusSink {
  std::vector<StatusPacket> got;
  void onStatus(const StatusPacket& s) override { got.push_back(s); }
};

Bytes status(Family f, uint8_t id, const Bytes& data) {
  uint8_t b[160];
  const size_t n = encodeStatus(f, id, 0, data.data(), static_cast<uint16_t>(data.size()), b, sizeof b);
  return Bytes(b, b + n);
}

// Random replies (data with FF FF FD runs for the stuffing), their bytes.
Bytes randomReplies(Family f, std::mt19937& rng, std::vector<Bytes>& datas, std::vector<uint8_t>& ids, int count) {
  Bytes wire;
  for (int k = 0; k < count; ++k) {
    Bytes d(rng() % 20);
    for (auto& c : d) c = rng() % 3 == 0 ? 0xFF : rng() % 2 ? 0xFD : static_cast<uint8_t>(rng());
    const uint8_t id = static_cast<uint8_t>(rng() % 253);
    const Bytes s = status(f, id, d);
    wire.insert(wire.end(), s.begin(), s.end());
    datas.push_back(d);
    ids.push_back(id);
  }
  return wire;
}

void feedChunked(ReplyParser& p, const Bytes& wire, std::mt19937& rng, Collect& sink) {
  size_t at = 0;
  while (at < wire.size()) {
    const size_t n = std::min<size_t>(wire.size() - at, 1 + rng() % 40);
    p.feed(wire.data() + at, n, sink);
    at += n;
  }
}

}  // namespace

TEST(ReplyParser, EveryReplyInAnyChunking) {
  for (int f = 0; f < kFamilyCount; ++f) {
    for (unsigned seed = 1; seed <= 200; ++seed) {
      std::mt19937 rng(seed);
      std::vector<Bytes> datas;
      std::vector<uint8_t> ids;
      const Bytes wire = randomReplies(static_cast<Family>(f), rng, datas, ids, 8);
      ReplyParser p(static_cast<Family>(f));
      Collect sink;
      feedChunked(p, wire, rng, sink);
      ASSERT_EQ(sink.got.size(), datas.size()) << "family " << f << " seed " << seed;
      for (size_t k = 0; k < datas.size(); ++k) {
        EXPECT_EQ(sink.got[k].id, ids[k]);
        EXPECT_EQ(Bytes(sink.got[k].data, sink.got[k].data + sink.got[k].length), datas[k]);
      }
      EXPECT_EQ(p.counts().checksum_errors + p.counts().dropped_bytes, 0u);
    }
  }
}

// DXL's CRC-16 lets no false header through; STS's 8-bit checksum passes
// one in 256, which may swallow the real packet behind it: a few allowed.
TEST(ReplyParser, GarbageAndCorruptionCostOnlyTheHitPackets) {
  for (int f = 0; f < kFamilyCount; ++f) {
    int extra_losses = 0;
    for (unsigned seed = 1; seed <= 300; ++seed) {
      std::mt19937 rng(seed);
      std::vector<Bytes> datas;
      std::vector<uint8_t> ids;
      Bytes wire = randomReplies(static_cast<Family>(f), rng, datas, ids, 6);
      // Garbage before (header-like bytes too), and one flipped bit in packet `hit`.
      Bytes noise(rng() % 12);
      for (auto& c : noise) c = rng() % 2 ? 0xFF : static_cast<uint8_t>(rng());
      size_t start = 0, hit = rng() % datas.size();
      for (size_t k = 0; k < hit; ++k) start += status(static_cast<Family>(f), ids[k], datas[k]).size();
      const size_t len = status(static_cast<Family>(f), ids[hit], datas[hit]).size();
      wire[start + rng() % len] ^= static_cast<uint8_t>(1u << (rng() % 8));
      wire.insert(wire.begin(), noise.begin(), noise.end());
      ReplyParser p(static_cast<Family>(f));
      Collect sink;
      feedChunked(p, wire, rng, sink);
      p.flush(sink);  // the line went quiet: a false header inside the hit packet waits no longer
      // Every packet but the hit one arrives intact; nothing invented.
      std::vector<Bytes> want;
      for (size_t k = 0; k < datas.size(); ++k) if (k != hit) want.push_back(datas[k]);
      std::vector<Bytes> got;
      for (auto& s : sink.got) got.push_back(Bytes(s.data, s.data + s.length));
      size_t found = 0;
      for (auto& w : want) {
        for (size_t g = found; g < got.size(); ++g) if (got[g] == w) { found = g + 1; goto next; }
        ++extra_losses;
        break;
      next:;
      }
      EXPECT_LE(sink.got.size(), datas.size()) << seed;
    }
    EXPECT_LE(extra_losses, f == 0 ? 6 : 0) << "family " << f;
  }
}

TEST(ReplyParser, ACorruptChecksumIsCountedAndSkipSkipsTheEcho) {
  Bytes s = status(Family::kSts, 3, {1, 2});
  s.back() ^= 1;
  ReplyParser p(Family::kSts);
  Collect sink;
  p.feed(s.data(), s.size(), sink);
  EXPECT_EQ(sink.got.size(), 0u);
  EXPECT_EQ(p.counts().checksum_errors, 1u);
  uint8_t echo[16];
  const size_t n = encodeRead(Family::kSts, 3, 56, 2, echo, sizeof echo);
  p.skip(n);
  p.feed(echo, n, sink);
  const Bytes good = status(Family::kSts, 3, {7, 8});
  p.feed(good.data(), good.size(), sink);
  ASSERT_EQ(sink.got.size(), 1u);
  EXPECT_EQ(sink.got[0].data[0], 7);
}

TEST(ReplyParser, TimeoutsByTickNameTheSilentIds) {
  ReplyParser p(Family::kDxl2);
  Collect sink;
  const uint8_t ids[3] = {1, 2, 3};
  p.expect(ids, 3, 10);
  const Bytes s = status(Family::kDxl2, 2, {0});
  p.feed(s.data(), s.size(), sink);
  uint8_t missing[4];
  EXPECT_EQ(p.expire(9, missing, 4), 0u);  // not yet
  ASSERT_EQ(p.expire(10, missing, 4), 2u);
  EXPECT_EQ(missing[0], 1);
  EXPECT_EQ(missing[1], 3);
  EXPECT_EQ(p.counts().timeouts, 2u);
  EXPECT_EQ(p.expire(11, missing, 4), 0u);  // reported once
}

// --- the simulated bus ------------------------------------------------------

namespace {
// Sends a packet at now and collects every reply byte once the line is idle.
Bytes exchange(SimBus& bus, const uint8_t* pkt, size_t n, uint32_t now, uint32_t* done) {
  bus.write(pkt, n, now);
  *done = bus.idleAt(now);
  Bytes all(bus.pending());
  EXPECT_EQ(bus.read(all.data(), all.size(), *done - 1), all.size() - 1) << "the last byte ends at idleAt";
  all.resize(all.size() - 1);
  uint8_t last;
  EXPECT_EQ(bus.read(&last, 1, *done), 1u);
  all.push_back(last);
  return all;
}
}  // namespace

TEST(SimBus, AnswersPingAndReadByteExactAfterTheReturnDelay) {
  for (int f = 0; f < kFamilyCount; ++f) {
    const Family fam = static_cast<Family>(f);
    SimBus bus(fam, 1000000);
    SimServo* s = bus.add(5, 1234);
    s->set(Reg::kReturnDelay, 250);  // 500 us
    uint8_t pkt[32];
    const Register& pos = reg(fam, Reg::kPresentPosition);
    const size_t n = encodeRead(fam, 5, pos.address, pos.size, pkt, sizeof pkt);
    bus.write(pkt, n, 1000);
    EXPECT_EQ(bus.read(pkt, sizeof pkt, 1000 + n * 10 + 499), 0u) << "nothing before the return delay";
    uint8_t out[32];
    const size_t got = bus.read(out, sizeof out, 1000 + n * 10 + 500 + 300);
    uint8_t want_data[4];
    encodeValue(pos, 1234, want_data);
    uint8_t want[32];
    const size_t wn = encodeStatus(fam, 5, 0, want_data, pos.size, want, sizeof want);
    ASSERT_EQ(got, wn);
    EXPECT_EQ(Bytes(out, out + got), Bytes(want, want + wn));
    EXPECT_EQ(bus.idleAt(0), 0u);
  }
}

TEST(SimBus, MovesWithinItsSpeedAndAccelerationAndSyncReadsEveryServo) {
  for (int f = 0; f < kFamilyCount; ++f) {
    const Family fam = static_cast<Family>(f);
    SimBus bus(fam, 1000000);
    for (uint8_t id = 1; id <= 6; ++id) bus.add(id, 2048)->set(Reg::kTorqueEnable, 1);
    GoalCommand g[6];
    for (uint8_t k = 0; k < 6; ++k) g[k] = {static_cast<uint8_t>(k + 1), 2048 + 400 * (k % 2 ? 1 : -1), 800, 4000};
    uint8_t pkt[256];
    const size_t n = encodeGoalSyncWrite(fam, g, 6, pkt, sizeof pkt);
    ASSERT_GT(n, 0u);
    bus.write(pkt, n, 0);
    EXPECT_EQ(bus.pending(), 0u);  // a sync write has no reply
    float last = 2048.f, last_speed = 0.f;
    const float vmax = static_cast<float>(fam == Family::kSts ? 800 : 52 * 0.229 * 4096 / 60.0);
    for (uint32_t t = 1000; t <= 1200000; t += 1000) {
      bus.advance(t);
      const float p = bus.at(1).position();
      const float v = (p - last) / 1e-3f;
      EXPECT_LE(v, vmax * 1.001f + 1.f) << "t " << t;
      EXPECT_LE(v - last_speed, 4100.f * 1e-3f * 1.01f + 1.f) << "t " << t;
      last = p, last_speed = v;
    }
    EXPECT_NEAR(bus.at(1).position(), 2448.f, 0.5f);
    EXPECT_NEAR(bus.at(0).position(), 1648.f, 0.5f);
    const uint8_t ids[6] = {1, 2, 3, 4, 5, 6};
    const Register& pos = reg(fam, Reg::kPresentPosition);
    const size_t m = encodeSyncRead(fam, pos.address, pos.size, ids, 6, pkt, sizeof pkt);
    uint32_t done = 0;
    const Bytes wire = exchange(bus, pkt, m, 2000000, &done);
    ReplyParser p(fam);
    Collect sink;
    p.feed(wire.data(), wire.size(), sink);
    ASSERT_EQ(sink.got.size(), 6u);
    for (int k = 0; k < 6; ++k) {
      EXPECT_EQ(sink.got[k].id, k + 1);
      EXPECT_EQ(decodeValue(pos, sink.got[k].data), k % 2 ? 2448 : 1648);
    }
    // The line time is what the link budget says (return delay 0 here).
    TickTraffic t;
    t.servos = 6;
    t.read_bytes = pos.size;
    t.round_robin_bytes = 0;
    const uint32_t budget_us = lineMicros(syncReadBytes(fam, 6) + 6 * statusBytes(fam, pos.size), 1000000);
    EXPECT_EQ(done - 2000000, budget_us);
    EXPECT_EQ(goalSyncWriteBytes(fam, 6), n);
    EXPECT_EQ(syncReadBytes(fam, 6), m);
  }
}

TEST(SimBus, LoadRisesAgainstAnObstacleAndHeatFollows) {
  SimBus bus(Family::kSts, 1000000);
  SimServo* s = bus.add(1, 1000);
  s->set(Reg::kTorqueEnable, 1);
  s->setObstacle(1100, 1200);
  s->set(Reg::kGoalPosition, 1500);
  for (uint32_t t = 10000; t <= 600000000; t += 10000) bus.advance(t);
  EXPECT_NEAR(s->position(), 1100.f, 0.5f);
  EXPECT_EQ(s->get(Reg::kPresentLoad), 1000);
  EXPECT_GT(s->temperature(), 60.f);
  EXPECT_EQ(s->errorBits(), 0x04);  // over Max_Temperature_Limit 70 after 10 min at full load
}

TEST(SimBus, FaultsMissingCorruptNoisyStalledAndPowerUpElsewhere) {
  SimBus bus(Family::kDxl2, 1000000);
  bus.add(1, 3000);  // powers up elsewhere than a firmware would expect
  SimServo* two = bus.add(2, 100);
  uint8_t pkt[64], out[256];
  const Register& pos = reg(Family::kDxl2, Reg::kPresentPosition);
  const uint8_t ids[2] = {1, 2};
  size_t n = encodeSyncRead(Family::kDxl2, pos.address, pos.size, ids, 2, pkt, sizeof pkt);
  two->missing = true;
  bus.write(pkt, n, 0);
  ReplyParser p(Family::kDxl2);
  Collect sink;
  p.expect(ids, 2, 1);
  p.feed(out, bus.read(out, sizeof out, 100000), sink);
  ASSERT_EQ(sink.got.size(), 1u);
  EXPECT_EQ(decodeValue(pos, sink.got[0].data), 3000);
  uint8_t missing[2];
  ASSERT_EQ(p.expire(1, missing, 2), 1u);
  EXPECT_EQ(missing[0], 2);
  two->missing = false;
  two->corrupt_replies = 1;
  bus.write(pkt, n, 200000);
  p.feed(out, bus.read(out, sizeof out, 300000), sink);
  EXPECT_EQ(sink.got.size(), 2u);
  EXPECT_EQ(p.counts().checksum_errors, 1u);
  // Stalled: the goal is written, the servo does not move, the load rises.
  two->stalled = true;
  two->set(Reg::kTorqueEnable, 1);
  two->set(Reg::kGoalPosition, 900);
  for (uint32_t t = 310000; t < 900000; t += 1000) bus.advance(t);
  EXPECT_EQ(two->get(Reg::kPresentPosition), 100);
  EXPECT_EQ(two->get(Reg::kPresentLoad), 1000);
  // A noisy line: some replies lost to the CRC, none invented.
  bus.setNoise(20, 7);
  size_t sent = 0;
  for (int k = 0; k < 200; ++k) {
    bus.write(pkt, n, 1000000 + k * 1000);
    p.feed(out, bus.read(out, sizeof out, 1000000 + k * 1000 + 999), sink);
    sent += 2;
  }
  const size_t good = sink.got.size() - 2;
  EXPECT_LT(good, sent);
  EXPECT_GT(good, sent / 2);
  EXPECT_GT(p.counts().checksum_errors, 1u);
  for (size_t k = 2; k < sink.got.size(); ++k) {
    const int32_t v = decodeValue(pos, sink.got[k].data);
    EXPECT_TRUE(v == 3000 || v == 100) << v;
  }
}

TEST(SimBus, WriteChangesTheIdAndBroadcastPingFindsEveryDxl) {
  SimBus bus(Family::kDxl2, 57600);
  bus.add(1, 0);
  bus.add(7, 0);
  uint8_t pkt[32], out[128];
  const uint8_t new_id = 9;
  size_t n = encodeWrite(Family::kDxl2, 7, reg(Family::kDxl2, Reg::kId).address, &new_id, 1, pkt, sizeof pkt);
  bus.write(pkt, n, 0);
  ReplyParser p(Family::kDxl2);
  Collect sink;
  p.feed(out, bus.read(out, sizeof out, 100000), sink);
  ASSERT_EQ(sink.got.size(), 1u);
  EXPECT_EQ(sink.got[0].id, 9);  // answers under its new id
  n = encodePing(Family::kDxl2, kBroadcastId, pkt, sizeof pkt);
  bus.write(pkt, n, 200000);
  p.feed(out, bus.read(out, sizeof out, 400000), sink);
  ASSERT_EQ(sink.got.size(), 3u);
  EXPECT_EQ(sink.got[1].id, 1);
  EXPECT_EQ(sink.got[2].id, 9);
  EXPECT_EQ(sink.got[2].data[0] | (sink.got[2].data[1] << 8), 1060);
}

TEST(LinkBudget, SixSts3215At1MbpsAnd115200) {
  TickTraffic t;  // 6 servos, position (2 B), one 2-byte round-robin read, delay 0
  const LinkBudget fast = tickBudget(Family::kSts, 1000000, t);
  EXPECT_EQ(fast.tx_bytes, 56u + 14u + 8u);
  EXPECT_EQ(fast.rx_bytes, 6u * 8u + 8u);
  EXPECT_EQ(fast.us, (78u + 56u) * 10u);
  const LinkBudget slow = tickBudget(Family::kSts, 115200, t);
  EXPECT_EQ(slow.us, (134u * 10u * 1000000u + 115199u) / 115200u);
  t.return_delay = 250;  // the factory default: 500 us a reply
  EXPECT_EQ(tickBudget(Family::kSts, 1000000, t).us, fast.us + 7u * 500u);
}
