#include "wiiarm/bus_reply_parser.h"

#include <cstring>

#include "wiiarm/bus_packets.h"

namespace wiiarm {
namespace servo_bus {

void ReplyParser::feed(const uint8_t* data, size_t n, StatusSink& sink) {
  while (n > 0) {
    if (skip_ > 0) {
      const size_t k = skip_ < n ? skip_ : n;
      skip_ -= k; data += k; n -= k;
      continue;
    }
    const size_t room = kBufferBytes - len_;
    const size_t k = n < room ? n : room;
    memcpy(buf_ + len_, data, k);
    len_ += k; data += k; n -= k;
    scan(sink);
  }
}

void ReplyParser::flush(StatusSink& sink) {
  scan(sink);
  while (len_ > 0) {  // what is left waits for bytes that will not come
    ++counts_.dropped_bytes;
    drop(1);
    scan(sink);
  }
}

void ReplyParser::drop(size_t n) {
  memmove(buf_, buf_ + n, len_ - n);
  len_ -= n;
}

void ReplyParser::scan(StatusSink& sink) {
  StatusPacket packet;
  while (len_ > 0) {
    const int r = tryPacket(packet);
    if (r == 0) {
      if (len_ == kBufferBytes) { ++counts_.dropped_bytes; drop(1); continue; }  // cannot happen: sizes bound it
      return;
    }
    if (r < 0) { ++counts_.dropped_bytes; drop(1); continue; }
    drop(static_cast<size_t>(r));
    const uint8_t bit = static_cast<uint8_t>(1u << (packet.id & 7));
    if (expected_[packet.id >> 3] & bit) {
      expected_[packet.id >> 3] &= static_cast<uint8_t>(~bit);
      --expected_count_;
    } else {
      ++counts_.unexpected;
    }
    ++counts_.packets;
    sink.onStatus(packet);
  }
}

int ReplyParser::tryPacket(StatusPacket& out) {
  const uint8_t* b = buf_;
  if (b[0] != 0xFF) return -1;
  if (len_ >= 2 && b[1] != 0xFF) return -1;
  if (family_ == Family::kSts) {
    if (len_ < 4) return 0;
    if (b[2] > 0xFD || b[3] < 2) return -1;
    if (b[3] - 2 > kMaxStatusData) { ++counts_.oversize; return -1; }
    const size_t total = static_cast<size_t>(b[3]) + 4;
    if (len_ < 5) return 0;
    if (b[4] > 0x7F) return -1;
    if (len_ < total) return 0;
    if (stsChecksum(b + 2, total - 3) != b[total - 1]) { ++counts_.checksum_errors; return -1; }
    out.id = b[2];
    out.error = b[4];
    out.length = static_cast<uint16_t>(b[3] - 2);
    memcpy(out.data, b + 5, out.length);
    return static_cast<int>(total);
  }
  if (len_ < 3) return 0;
  if (b[2] != 0xFD) return -1;
  if (len_ < 4) return 0;
  if (b[3] != 0x00) return -1;  // FF FF FD FD is stuffed data, no header
  if (len_ < 8) return 0;
  const size_t length = b[5] | (static_cast<size_t>(b[6]) << 8);
  if (b[4] > kMaxServoId || b[7] != inst::kDxlStatus || length < 4) return -1;
  // Stuffing can at most add one byte per three.
  if (length > 4 + kMaxStatusData + kMaxStatusData / 3 + 1) { ++counts_.oversize; return -1; }
  const size_t total = 7 + length;
  if (len_ < total) return 0;
  const uint16_t crc = dxlCrc(0, b, total - 2);
  if ((crc & 0xFF) != b[total - 2] || (crc >> 8) != b[total - 1]) { ++counts_.checksum_errors; return -1; }
  // Unstuff INST, ERR, data (the instruction byte starts the pattern search).
  uint8_t plain[kMaxStatusData + 2];
  const size_t n = dxlUnstuff(b + 7, total - 9, plain, sizeof plain);
  if (n == SIZE_MAX) { ++counts_.oversize; return -1; }
  if (n < 2) return -1;
  out.error = plain[1];
  memcpy(out.data, plain + 2, n - 2);
  out.length = static_cast<uint16_t>(n - 2);
  out.id = b[4];
  return static_cast<int>(total);
}

void ReplyParser::expect(const uint8_t* ids, uint8_t n, uint32_t deadline) {
  memset(expected_, 0, sizeof expected_);
  expected_count_ = 0;
  for (uint8_t k = 0; k < n; ++k) {
    const uint8_t bit = static_cast<uint8_t>(1u << (ids[k] & 7));
    if (!(expected_[ids[k] >> 3] & bit)) { expected_[ids[k] >> 3] |= bit; ++expected_count_; }
  }
  deadline_ = deadline;
}

uint8_t ReplyParser::expire(uint32_t now, uint8_t* missing, uint8_t cap) {
  if (expected_count_ == 0 || static_cast<int32_t>(now - deadline_) < 0) return 0;
  uint8_t found = 0;
  for (int id = 0; id < 256; ++id) {
    if (expected_[id >> 3] & (1u << (id & 7))) {
      if (found < cap) missing[found] = static_cast<uint8_t>(id);
      ++found;
      ++counts_.timeouts;
    }
  }
  memset(expected_, 0, sizeof expected_);
  expected_count_ = 0;
  return found < cap ? found : cap;
}

void ReplyParser::reset() {
  len_ = 0;
  skip_ = 0;
  memset(expected_, 0, sizeof expected_);
  expected_count_ = 0;
}

}  // namespace servo_bus
}  // namespace wiiarm
