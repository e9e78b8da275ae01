// The ESP32 console's non-blocking write budget (firmware/src/esp32/line_budget.h):
// what it lets through never exceeds what the line drains plus the budget,
// so a write never waits in uart_write_bytes.
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>

#include "../../../firmware/src/esp32/line_budget.h"

using wiiarm::esp32::LineBudget;

namespace {
constexpr uint32_t kCap = 1024, kOverhead = 32, kBaud = 230400;  // the console port's figures
}

TEST(LineBudget, IdleLineOffersTheBudgetLessOneHeader) {
  LineBudget b(kCap, kOverhead);
  b.start(kBaud, 1000);
  EXPECT_EQ(b.room(1000), kCap - kOverhead);
  EXPECT_EQ(b.room(5000000), kCap - kOverhead);  // idle time is not banked
}

TEST(LineBudget, FloodNeverQueuesMoreThanTheBudget) {
  // Writers taking all the room every 50 us, every 1 ms or every 10 ms (the
  // control tick) for 2 s, against an exact simulation of the line: the
  // model never counts fewer bytes than are really queued, what is really
  // queued plus one header per write in flight stays within the budget, and
  // close to the line rate gets through.
  for (uint64_t step : {50u, 1000u, 10000u}) {
    LineBudget b(kCap, kOverhead);
    b.start(kBaud, 0);
    double real = 0;  // bytes really waiting for the line
    uint64_t written = 0;
    std::deque<uint64_t> ends;  // real writes whose data is not all on the wire
    for (uint64_t t = 0; t <= 2000000; t += step) {
      real = std::max(0.0, real - double(step) * (kBaud / 10) / 1e6);
      const size_t n = b.room(t);
      ASSERT_LE(b.writesInFlight(), LineBudget::kMaxWrites);
      ASSERT_GE(double(b.queuedData()) + 1.0, real) << "step " << step << " t=" << t;
      if (n > 0) {
        b.spend(n);
        real += double(n);
        written += n;
        ends.push_back(written);
      }
      while (!ends.empty() && double(ends.front()) <= double(written) - real) ends.pop_front();
      ASSERT_LE(real + double(ends.size()) * kOverhead, double(kCap)) << "step " << step << " t=" << t;
    }
    EXPECT_GT(double(written), 0.95 * 2.0 * (kBaud / 10) - kCap) << "step " << step;
  }
}

TEST(LineBudget, TelemetryLinesAtTheTickRateAllFit) {
  // 100 records/s of 107 bytes (PROTOCOL.md section 7) plus a 60-byte reply
  // each tick: 16.7 kB/s of 23 kB/s, never refused.
  LineBudget b(kCap, kOverhead);
  b.start(kBaud, 0);
  for (uint64_t t = 0; t < 5000000; t += 10000) {
    ASSERT_GE(b.room(t), 107u) << t;
    b.spend(107);
    ASSERT_GE(b.room(t + 50), 60u) << t;
    b.spend(60);
  }
}

TEST(LineBudget, DrainsAtTheLineRateKeepingFractions) {
  LineBudget b(4096, 0);
  b.start(2400, 0);  // 240 bytes/s: one byte every 4166.7 us
  b.spend(1000);
  uint64_t t = 0;
  for (int i = 0; i < 1000; ++i) {  // 1 s in 1 ms steps: each step drains a quarter byte
    t += 1000;
    b.room(t);
  }
  EXPECT_GE(b.queuedData(), 760u);  // 240 bytes left the line, not 0 (fractions lost) ...
  EXPECT_LE(b.queuedData(), 761u);  // ... nor more than the line rate
  b.room(t + 10000000);
  EXPECT_EQ(b.queuedData(), 0u);
}

TEST(LineBudget, ClockGoingBackwardsKeepsTheBacklog) {
  LineBudget b(kCap, kOverhead);
  b.start(kBaud, 1000000);
  b.spend(500);
  EXPECT_EQ(b.room(10), kCap - (500 + kOverhead) - kOverhead);
}

TEST(LineBudget, ZeroBaudNeverDrainsAndNeverOverflows) {
  LineBudget b(kCap, kOverhead);
  b.start(0, 0);
  b.spend(b.room(0));
  EXPECT_EQ(b.room(1000000000), 0u);
}
