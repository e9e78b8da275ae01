// Status packets out of the bytes a bus servo line delivers, in any
// chunking: garbage, line noise and a packet cut by a checksum or CRC
// error are skipped (the parser resynchronises on the next header inside
// what it already holds) and counted. Timeouts are by control ticks: the
// caller says which ids must answer by which tick; those still silent then
// are reported once and counted. No heap, no blocking, no float.
//
// The rules of a valid status follow the SDKs' rxPacket (scservo_sdk
// protocol_packet_handler.py; DynamixelSDK protocol2_packet_handler.cpp):
// STS: id <= 0xFD, LEN >= 2, ERR <= 0x7F, checksum; DXL: the 4-byte header,
// id <= 0xFC, INST 0x55, LEN >= 4, CRC over the stuffed bytes, then
// unstuffed.
//
// On a one-wire half-duplex line the host also receives its own
// instruction packets: skip(n) drops the next n bytes (the echo of what was
// sent); a DXL instruction would be refused by its INST anyway, an STS one
// would read as a status with ERR = INST.
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/bus_registers.h"

namespace wiiarm {
namespace servo_bus {

constexpr uint16_t kMaxStatusData = 64;

struct StatusPacket {
  uint8_t id = 0;
  uint8_t error = 0;
  uint16_t length = 0;  // data bytes (unstuffed)
  uint8_t data[kMaxStatusData] = {};
};

class StatusSink {
 public:
  virtual ~StatusSink() = default;
  virtual void onStatus(const StatusPacket& s) = 0;
};

struct ParserCounts {
  uint32_t packets = 0;        // valid status packets delivered
  uint32_t checksum_errors = 0;  // headers whose checksum / CRC failed
  uint32_t dropped_bytes = 0;  // bytes skipped while looking for a header
  uint32_t oversize = 0;       // headers announcing more than kMaxStatusData
  uint32_t timeouts = 0;       // expected answers that never came
  uint32_t unexpected = 0;     // valid packets from an id nobody waited for
};

class ReplyParser {
 public:
  explicit ReplyParser(Family f) : family_(f) {}

  void feed(const uint8_t* data, size_t n, StatusSink& sink);
  void skip(size_t n) { skip_ += n; }
  // The line has gone quiet (once a tick, before the next request): a
  // header that still waits for bytes is garbage or a cut packet, so
  // whatever valid packets it held back are delivered and the rest dropped.
  void flush(StatusSink& sink);

  // These ids must answer by tick `deadline` (replaces what was expected).
  void expect(const uint8_t* ids, uint8_t n, uint32_t deadline);
  // At tick `now`: the expected ids still silent once the deadline has
  // come (written to missing, at most cap; returns how many, counts them).
  uint8_t expire(uint32_t now, uint8_t* missing, uint8_t cap);
  bool waiting() const { return expected_count_ > 0; }

  const ParserCounts& counts() const { return counts_; }
  void reset();  // drops what is buffered and expected, keeps the counts

 private:
  static constexpr size_t kBufferBytes = 2 * (kMaxStatusData + 16) + 16;
  Family family_;
  uint8_t buf_[kBufferBytes] = {};
  size_t len_ = 0;
  size_t skip_ = 0;
  ParserCounts counts_;
  uint8_t expected_[32] = {};  // bitmap of 256 ids
  uint8_t expected_count_ = 0;
  uint32_t deadline_ = 0;

  void scan(StatusSink& sink);
  // >0: a packet of that many bytes at buf_[0]; 0: need more; -1: not a packet here.
  int tryPacket(StatusPacket& out);
  void drop(size_t n);
};

}  // namespace servo_bus
}  // namespace wiiarm
