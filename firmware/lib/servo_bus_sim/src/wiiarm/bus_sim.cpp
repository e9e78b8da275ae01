#include "wiiarm/bus_sim.h"

#include <cstring>

#include "wiiarm/bus_packets.h"

namespace wiiarm {
namespace servo_bus {

SimServo* SimBus::add(uint8_t id, int32_t position) {
  if (count_ >= kMaxServos || id > kMaxServoId) return nullptr;
  servos_[count_].init(family_, id, position);
  return &servos_[count_++];
}

SimServo* SimBus::servo(uint8_t id) {
  for (int i = 0; i < count_; ++i)
    if (servos_[i].id() == id) return &servos_[i];
  return nullptr;
}

uint64_t SimBus::tick(uint32_t now_us) {
  if (!clock_started_) { clock_started_ = true; last_now_us_ = now_us; clock_ = 0; }
  const int32_t d = static_cast<int32_t>(now_us - last_now_us_);
  if (d > 0) { clock_ += static_cast<uint64_t>(d) * 10u; last_now_us_ = now_us; }
  return clock_;
}

uint32_t SimBus::idleAt(uint32_t now_us) const {
  if (out_len_ == 0) return now_us;
  const uint64_t last = out_time_[(out_head_ + out_len_ - 1) % kOutBytes];
  const uint64_t ahead = last > clock_ ? (last - clock_ + 9) / 10 : 0;
  return last_now_us_ + static_cast<uint32_t>(ahead);
}

void SimBus::advance(uint32_t now_us) {
  const uint64_t t = tick(now_us);
  if (t <= last_step_) return;
  const uint64_t dt_us = (t - last_step_) / 10;
  if (dt_us == 0) return;
  last_step_ += dt_us * 10;
  for (int i = 0; i < count_; ++i) servos_[i].step(static_cast<uint32_t>(dt_us > 1000000 ? 1000000 : dt_us));
}

void SimBus::write(const uint8_t* data, size_t n, uint32_t now_us) {
  const uint64_t t = tick(now_us);
  uint64_t at = line_free_ > t ? line_free_ : t;
  for (size_t i = 0; i < n; ++i) {
    at += byteTime();
    if (in_len_ == sizeof in_) { memmove(in_, in_ + 1, --in_len_); ++counts_.dropped_bytes; }
    in_[in_len_++] = data[i];
    for (;;) {  // decode what the byte completes; resync inside the buffer
      if (in_len_ == 0) break;
      const int r = tryInstruction(at);
      if (r == 0) break;
      const size_t drop = r > 0 ? static_cast<size_t>(r) : 1;
      if (r < 0) ++counts_.dropped_bytes;
      memmove(in_, in_ + drop, in_len_ - drop);
      in_len_ -= drop;
    }
  }
  line_free_ = at;
}

int SimBus::tryInstruction(uint64_t end) {
  const uint8_t* b = in_;
  const size_t len = in_len_;
  if (b[0] != 0xFF) return -1;
  if (len < 2) return 0;
  if (b[1] != 0xFF) return -1;
  uint8_t params[300];
  if (family_ == Family::kSts) {
    if (len < 4) return 0;
    if (b[2] == 0xFF || b[3] < 2) return -1;
    const size_t total = static_cast<size_t>(b[3]) + 4;
    if (len < total) return 0;
    if (stsChecksum(b + 2, total - 3) != b[total - 1]) { ++counts_.checksum_errors; return -1; }
    ++counts_.instructions;
    memcpy(params, b + 5, total - 6);
    execute(b[2], b[4], params, total - 6, end);
    return static_cast<int>(total);
  }
  if (len < 3) return 0;
  if (b[2] != 0xFD) return -1;
  if (len < 4) return 0;
  if (b[3] != 0x00) return -1;
  if (len < 8) return 0;
  const size_t length = b[5] | (static_cast<size_t>(b[6]) << 8);
  if (length < 3 || length + 7 > sizeof in_) return -1;
  const size_t total = 7 + length;
  if (len < total) return 0;
  const uint16_t crc = dxlCrc(0, b, total - 2);
  if ((crc & 0xFF) != b[total - 2] || (crc >> 8) != b[total - 1]) { ++counts_.checksum_errors; return -1; }
  // Unstuff INST and the parameters (the instruction byte starts the pattern search).
  uint8_t plain[sizeof in_];
  const size_t n = dxlUnstuff(b + 7, total - 9, plain, sizeof plain);
  if (n == SIZE_MAX || n < 1) return -1;
  memcpy(params, plain + 1, n - 1);
  ++counts_.instructions;
  execute(b[4], b[7], params, n - 1, end);
  return static_cast<int>(total);
}

void SimBus::reply(SimServo& s, uint8_t error, const uint8_t* data, uint16_t n, uint64_t* start) {
  if (s.missing) return;
  uint8_t packet[SimServo::kTableBytes + 32];
  size_t len = encodeStatus(family_, s.id(), error | s.errorBits(), data, n, packet, sizeof packet);
  if (len == 0) return;
  if (s.corrupt_replies > 0) { --s.corrupt_replies; packet[len - 1] ^= 0x5A; }
  uint64_t at = *start + static_cast<uint64_t>(s.returnDelayUs()) * 10u;
  if (at < reply_free_) at = reply_free_;
  for (size_t i = 0; i < len; ++i) {
    uint8_t c = packet[i];
    if (noise_ > 0 && random() % 1000u < noise_) c ^= static_cast<uint8_t>(1u << (random() % 8u));
    at += byteTime();
    if (out_len_ == kOutBytes) { ++counts_.overflow_bytes; continue; }
    ++counts_.reply_bytes;
    const size_t slot = (out_head_ + out_len_) % kOutBytes;
    out_[slot] = c;
    out_time_[slot] = at;
    ++out_len_;
  }
  reply_free_ = at;
  *start = at;  // the next servo of a SYNC_READ answers after this one
  ++counts_.replies;
}

void SimBus::execute(uint8_t id, uint8_t instruction, const uint8_t* p, size_t n, uint64_t end) {
  const bool sts = family_ == Family::kSts;
  const size_t field = sts ? 1 : 2;  // address / length field bytes
  auto u = [&](size_t at) -> uint16_t { return sts ? p[at] : static_cast<uint16_t>(p[at] | (p[at + 1] << 8)); };
  uint64_t start = end;
  uint8_t data[SimServo::kTableBytes];
  const uint8_t kAccessError = sts ? 0x08 : 0x07;  // STS: the SDK's "OverEle" bit stands in; DXL: Access Error
  switch (instruction) {
    case inst::kPing: {
      for (int i = 0; i < count_; ++i) {
        SimServo& s = servos_[i];
        if (id != s.id() && !(id == kBroadcastId && !sts)) continue;
        // DXL: model number and firmware version; STS: no data (scservo_sdk then reads address 3).
        const uint16_t model = static_cast<uint16_t>(s.get(Reg::kModelNumber));
        const uint8_t info[3] = {static_cast<uint8_t>(model), static_cast<uint8_t>(model >> 8), 45};
        reply(s, 0, info, sts ? 0 : 3, &start);
      }
      return;
    }
    case inst::kRead: {
      if (n != 2 * field || id == kBroadcastId) return;
      SimServo* s = servo(id);
      if (!s) return;
      const uint16_t addr = u(0), len = u(field);
      if (len > sizeof data || !s->readTable(addr, data, len)) { reply(*s, kAccessError, nullptr, 0, &start); return; }
      reply(*s, 0, data, len, &start);
      return;
    }
    case inst::kWrite: {
      if (n <= field) return;
      const uint16_t addr = u(0);
      for (int i = 0; i < count_; ++i) {
        SimServo& s = servos_[i];
        if (id != s.id() && id != kBroadcastId) continue;
        const bool ok = s.writeTable(addr, p + field, static_cast<uint16_t>(n - field));
        if (id != kBroadcastId) reply(s, ok ? 0 : kAccessError, nullptr, 0, &start);
        if (id != kBroadcastId) return;  // the id may just have changed: one servo
      }
      return;
    }
    case inst::kSyncWrite: {
      if (id != kBroadcastId || n < 2 * field) return;
      const uint16_t addr = u(0), len = u(field);
      if (len == 0) return;
      for (size_t at = 2 * field; at + 1 + len <= n; at += 1 + len) {
        SimServo* s = servo(p[at]);
        if (s) s->writeTable(addr, p + at + 1, len);
      }
      return;
    }
    case inst::kSyncRead: {
      if (id != kBroadcastId || n < 2 * field) return;
      const uint16_t addr = u(0), len = u(field);
      if (len == 0 || len > sizeof data) return;
      for (size_t at = 2 * field; at < n; ++at) {
        SimServo* s = servo(p[at]);
        if (!s || !s->readTable(addr, data, len)) continue;
        reply(*s, 0, data, len, &start);
      }
      return;
    }
    default:
      return;  // REG_WRITE, ACTION, ...: not simulated
  }
}

size_t SimBus::read(uint8_t* out, size_t cap, uint32_t now_us) {
  const uint64_t t = tick(now_us);
  size_t k = 0;
  while (k < cap && out_len_ > 0 && out_time_[out_head_] <= t) {
    out[k++] = out_[out_head_];
    out_head_ = (out_head_ + 1) % kOutBytes;
    --out_len_;
  }
  return k;
}

uint32_t SimBus::random() {  // xorshift32: the same noise for the same seed
  rng_ ^= rng_ << 13;
  rng_ ^= rng_ >> 17;
  rng_ ^= rng_ << 5;
  return rng_;
}

}  // namespace servo_bus
}  // namespace wiiarm
