#include "wiiarm/bus_link_budget.h"

namespace wiiarm {
namespace servo_bus {
namespace {
// Address and data-length fields: one byte each for STS, two for DXL.
uint32_t fieldsBytes(Family f) { return f == Family::kSts ? 2 : 4; }
uint32_t goalBytesPerServo(Family f) { return f == Family::kSts ? 7 : 12; }  // as encodeGoalSyncWrite
}  // namespace

uint32_t goalSyncWriteBytes(Family f, uint8_t servos) {
  return familyInfo(f).instruction_overhead + fieldsBytes(f) + servos * (1 + goalBytesPerServo(f));
}
uint32_t syncReadBytes(Family f, uint8_t servos) {
  return familyInfo(f).instruction_overhead + fieldsBytes(f) + servos;
}
uint32_t readBytes(Family f) { return familyInfo(f).instruction_overhead + fieldsBytes(f); }
uint32_t statusBytes(Family f, uint16_t data_bytes) { return familyInfo(f).status_overhead + data_bytes; }

uint32_t lineMicros(uint32_t bytes, uint32_t baud) {
  if (baud == 0) return UINT32_MAX;
  const uint64_t bits = static_cast<uint64_t>(bytes) * 10u * 1000000u;
  const uint64_t us = (bits + baud - 1) / baud;
  return us > UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(us);
}

LinkBudget tickBudget(Family f, uint32_t baud, const TickTraffic& t) {
  LinkBudget b;
  if (t.servos == 0) return b;
  b.tx_bytes = goalSyncWriteBytes(f, t.servos) + syncReadBytes(f, t.servos);
  b.rx_bytes = t.servos * statusBytes(f, t.read_bytes);
  b.replies = t.servos;
  if (t.round_robin_bytes > 0) {
    b.tx_bytes += readBytes(f);
    b.rx_bytes += statusBytes(f, t.round_robin_bytes);
    b.replies += 1;
  }
  const uint64_t us = static_cast<uint64_t>(lineMicros(b.tx_bytes + b.rx_bytes, baud)) +
                      static_cast<uint64_t>(b.replies) * 2u * t.return_delay;
  b.us = us > UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(us);
  return b;
}

}  // namespace servo_bus
}  // namespace wiiarm
