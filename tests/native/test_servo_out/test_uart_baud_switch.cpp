// The servo line's baud change (firmware/src/esp32/uart_baud_switch.h) on a
// model UART: a 128-byte FIFO that shifts each byte out at the rate set
// when the byte starts. Nothing ever waits (no write larger than the FIFO's
// room), the rate never changes while a byte is on the wire or queued (a
// garbled Mini SSC frame), and every byte goes out at the rate asked for
// last before it was written, in the order written.
#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "../../../firmware/src/esp32/uart_baud_switch.h"

using wiiarm::esp32::UartBaudSwitch;
using wiiarm::esp32::UartTx;

namespace {

struct Byte {
  uint32_t id;    // write order
  uint32_t want;  // the rate asked for last when it was written
  size_t asks;    // how many rates had been asked for by then
};

// The model UART, and the switch in front of it as the ESP32 port uses it.
class Line final : public UartTx {
 public:
  static constexpr size_t kFifo = 128;
  explicit Line(uint32_t baud) : baud_(baud), want_(baud) { sw.start(baud, 0); }

  // ---- the test's side: time, writes, rate requests, the loop's service()
  void at(uint64_t t) {
    now_ = t;
    advance();
  }
  bool put(size_t len) {
    for (size_t i = 0; i < len; ++i) queued_.push_back({next_id_++, want_, asked.size()});
    std::vector<uint8_t> raw(len, 0);
    if (sw.write(*this, raw.data(), len, now_)) return true;
    queued_.resize(queued_.size() - len);  // dropped whole
    dropped += len;
    return false;
  }
  void ask(uint32_t baud) {
    want_ = baud;
    asked.push_back(baud);
    sw.setBaud(*this, baud, now_);
  }
  void service() { sw.service(*this, now_); }
  bool idle() const { return !busy_ && fifo_.empty() && queued_.empty(); }

  // ---- UartTx, as Serial2 without a ring buffer
  size_t room() override {
    advance();
    return kFifo - fifo_.size();
  }
  void write(const uint8_t*, size_t len) override {
    ASSERT_LE(len, room()) << "a write that would wait";
    ASSERT_LE(len, queued_.size());
    for (size_t i = 0; i < len; ++i) {
      fifo_.push_back({queued_.front(), now_});
      queued_.pop_front();
    }
    advance();
  }
  void setBaud(uint32_t baud) override {
    advance();
    if (busy_ || !fifo_.empty()) garbled = true;
    baud_ = baud;
    ++switches;
    switched_at = now_;
  }

  UartBaudSwitch sw;
  std::vector<uint32_t> asked;                  // every rate asked for, in order
  std::vector<std::pair<Byte, uint32_t>> wire;  // each byte and the rate it went out at
  bool garbled = false;
  int switches = 0;
  uint64_t switched_at = 0;
  size_t dropped = 0;

 private:
  // Each byte starts when the line is free and it is in the FIFO, at the
  // rate set at that moment; advance() runs after every change, so a rate
  // set at now_ applies to the bytes that start from now_ on.
  void advance() {
    for (;;) {
      if (busy_) {
        if (now_ < end_us_) return;
        busy_ = false;
      }
      if (fifo_.empty()) return;
      const auto [b, pushed] = fifo_.front();
      const uint64_t start = end_us_ > pushed ? end_us_ : pushed;
      if (start > now_) return;
      fifo_.pop_front();
      wire.push_back({b, baud_});
      busy_ = true;
      end_us_ = start + UartBaudSwitch::byteTimesUs(1, baud_);
    }
  }

  uint32_t baud_;
  uint32_t want_;
  uint64_t now_ = 0;
  std::deque<std::pair<Byte, uint64_t>> fifo_;  // and when it was written
  std::deque<Byte> queued_;  // accepted by the switch, not yet in the FIFO (its held bytes)
  bool busy_ = false;
  uint64_t end_us_ = 0;
  uint32_t next_id_ = 0;
};

// later_ok: a byte still held when another rate is asked for goes out at
// that later rate (the setting names the board's jumper; the latest is right).
void expectInOrderAtTheWantedRate(const Line& l, bool later_ok = false) {
  uint32_t last = 0;
  bool first = true;
  for (const auto& [b, baud] : l.wire) {
    bool ok = baud == b.want;
    for (size_t j = b.asks; later_ok && !ok && j < l.asked.size(); ++j) ok = l.asked[j] == baud;
    EXPECT_TRUE(ok) << "byte " << b.id << " went out at " << baud << ", wanted " << b.want;
    if (!first) EXPECT_GT(b.id, last) << "out of order";
    last = b.id;
    first = false;
  }
}

TEST(UartBaudSwitch, AFullFifoLeavesAtTheOldRateAndNothingWaits) {
  Line l(2400);
  l.at(1000);
  ASSERT_TRUE(l.put(126));  // 42 Mini SSC frames: ~0.5 s at 2400 baud
  ASSERT_TRUE(l.put(2));
  l.ask(9600);
  EXPECT_EQ(l.switches, 0) << "not while the old rate's bytes are queued";
  EXPECT_TRUE(l.sw.switching());
  // The control loop goes on at 100 Hz, writing a frame each tick.
  for (uint64_t t = 1000; t < 2000000; t += 10000) {
    l.at(t);
    l.put(3);
    l.service();
  }
  EXPECT_EQ(l.switches, 1);
  EXPECT_FALSE(l.garbled);
  EXPECT_EQ(l.dropped, 0u);
  // Made soon after the last old byte left (128 byte times + the guard).
  EXPECT_LE(l.switched_at, 1000 + UartBaudSwitch::byteTimesUs(128 + 2, 2400) + 10000);
  expectInOrderAtTheWantedRate(l);
  EXPECT_EQ(l.sw.baud(), 9600u);
}

TEST(UartBaudSwitch, HeldBytesGoOutWithoutAnotherWrite) {
  Line l(2400);
  l.at(0);
  l.put(60);
  l.ask(9600);
  l.put(30);  // held
  for (uint64_t t = 0; t < 1000000; t += 10000) {
    l.at(t);
    l.service();  // the loop's call; the application writes nothing more
  }
  l.at(1000000);
  EXPECT_TRUE(l.idle()) << "the last command must reach the board";
  EXPECT_EQ(l.wire.size(), 90u);
  EXPECT_FALSE(l.garbled);
  expectInOrderAtTheWantedRate(l);
}

TEST(UartBaudSwitch, AnIdleLineSwitchesAtOnceAndTheSameRateIsNoChange) {
  Line l(9600);
  l.at(5000);
  l.ask(2400);
  EXPECT_EQ(l.switches, 1);
  l.ask(2400);
  EXPECT_EQ(l.switches, 1);
  l.put(3);
  l.ask(9600);
  l.ask(2400);  // changed back before it was made: nothing to do
  EXPECT_FALSE(l.sw.switching());
  EXPECT_TRUE(l.put(3)) << "not held: no change pending";
  for (uint64_t t = 5000; t < 100000; t += 1000) {
    l.at(t);
    l.service();
  }
  EXPECT_EQ(l.switches, 1);
  EXPECT_FALSE(l.garbled);
  expectInOrderAtTheWantedRate(l);
}

TEST(UartBaudSwitch, WhatTheHoldBufferCannotTakeIsDroppedWholeAndCounted) {
  Line l(1200);
  l.at(0);
  l.put(128);
  l.ask(115200);
  size_t accepted = 0;
  for (int i = 0; i < 200; ++i) accepted += l.put(3) ? 3 : 0;
  EXPECT_EQ(accepted, UartBaudSwitch::kHoldBytes / 3 * 3);
  EXPECT_EQ(l.dropped, 600 - accepted);
  for (uint64_t t = 0; t < 3000000; t += 10000) {
    l.at(t);
    l.service();
  }
  EXPECT_TRUE(l.idle());
  EXPECT_EQ(l.wire.size(), 128 + accepted);
  EXPECT_FALSE(l.garbled);
  expectInOrderAtTheWantedRate(l);
}

// Random writes, rate changes and loop calls at random times.
TEST(UartBaudSwitch, RandomSessionsNeverGarbleOrReorder) {
  uint32_t rng = 99;
  auto next = [&rng] {
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
  };
  const uint32_t rates[] = {1200, 2400, 9600, 38400, 115200};
  for (int session = 0; session < 300; ++session) {
    Line l(rates[next() % 5]);
    uint64_t t = 0;
    for (int step = 0; step < 300; ++step) {
      t += next() % 20000;
      l.at(t);
      switch (next() % 6) {
        case 0: l.ask(rates[next() % 5]); break;
        case 1: case 2: l.put(1 + next() % 12); break;
        default: l.service(); break;
      }
    }
    for (int i = 0; i < 400; ++i) {  // let everything out
      t += 10000;
      l.at(t);
      l.service();
    }
    ASSERT_FALSE(l.garbled) << "session " << session;
    ASSERT_TRUE(l.idle()) << "session " << session;
    expectInOrderAtTheWantedRate(l, true);
    if (HasFailure()) FAIL() << "session " << session;
  }
}

}  // namespace
