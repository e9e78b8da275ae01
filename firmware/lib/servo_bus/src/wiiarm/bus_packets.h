// Instruction and status packets of both families, into a caller's buffer.
//
// Feetech STS/SMS (SCServo_Linux SCS.cpp, scservo_sdk protocol_packet_handler.py):
//   FF FF ID LEN INST PARAMS CHK, LEN = params + 2,
//   CHK = ~(ID + LEN + INST + sum(params)) & 0xFF; status: ERR in INST's place.
// Dynamixel Protocol 2.0 (ROBOTIS e-Manual "Protocol 2.0", DynamixelSDK
// protocol2_packet_handler.cpp):
//   FF FF FD 00 ID LEN_L LEN_H INST PARAMS CRC_L CRC_H, LEN = params + 3,
//   CRC-16 (poly 0x8005, init 0, MSB first) over every byte before it;
//   FF FF FD inside INST..PARAMS is sent FF FF FD FD (LEN counts the extra
//   byte, the CRC covers the stuffed bytes). Status: INST = 0x55, then ERR.
// Multi-byte parameters (addresses, lengths, values) are little-endian in
// both. Each encoder returns the packet's length, or 0 when the packet does
// not fit in cap bytes or its arguments are out of the protocol's range;
// nothing is written past cap.
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/bus_registers.h"

namespace wiiarm {
namespace servo_bus {

namespace inst {
constexpr uint8_t kPing = 0x01, kRead = 0x02, kWrite = 0x03, kRegWrite = 0x04, kAction = 0x05;
constexpr uint8_t kSyncRead = 0x82, kSyncWrite = 0x83;
constexpr uint8_t kDxlStatus = 0x55;
}  // namespace inst
constexpr uint8_t kBroadcastId = 0xFE;
constexpr uint8_t kMaxServoId = 0xFC;  // 253 is reserved by Dynamixel, 0xFD..0xFF are no ids

uint8_t stsChecksum(const uint8_t* from_id, size_t n);  // over ID..last param
uint16_t dxlCrc(uint16_t crc, const uint8_t* data, size_t n);
// Dynamixel unstuffing of INST..last param (or INST, ERR, data): FF FF FD FD
// becomes FF FF FD. Returns the bytes written, or SIZE_MAX past cap.
size_t dxlUnstuff(const uint8_t* in, size_t n, uint8_t* out, size_t cap);

// Builds one packet: header, then parameters appended one by one (Dynamixel
// stuffing applied as they come), then finish() writes length and checksum.
class PacketBuilder {
 public:
  PacketBuilder(Family f, uint8_t id, uint8_t inst, uint8_t* out, size_t cap);
  void u8(uint8_t b);
  void u16(uint16_t v) { u8(static_cast<uint8_t>(v)); u8(static_cast<uint8_t>(v >> 8)); }
  void bytes(const uint8_t* p, size_t n) { for (size_t i = 0; i < n; ++i) u8(p[i]); }
  // An address or data length: one byte for STS (refused above 255), two for DXL.
  void field(uint16_t v);
  size_t finish();  // the packet's length, 0 when it overflowed or was refused

 private:
  Family family_;
  uint8_t* out_;
  size_t cap_;
  size_t n_ = 0;
  uint8_t run_ = 0;  // DXL: how much of FF FF FD the last payload bytes match
  bool ok_ = true;
  void put(uint8_t b);
};

size_t encodePing(Family f, uint8_t id, uint8_t* out, size_t cap);
size_t encodeRead(Family f, uint8_t id, uint16_t address, uint16_t length, uint8_t* out, size_t cap);
size_t encodeWrite(Family f, uint8_t id, uint16_t address, const uint8_t* data, uint16_t length,
                   uint8_t* out, size_t cap);
// data: n * length bytes, servo k's at data + k * length. No reply.
size_t encodeSyncWrite(Family f, uint16_t address, uint16_t length, const uint8_t* ids,
                       const uint8_t* data, uint8_t n, uint8_t* out, size_t cap);
// Every listed servo answers with its own status packet, in the listed order.
size_t encodeSyncRead(Family f, uint16_t address, uint16_t length, const uint8_t* ids, uint8_t n,
                      uint8_t* out, size_t cap);
// A servo's answer (what the simulated servos send).
size_t encodeStatus(Family f, uint8_t id, uint8_t error, const uint8_t* data, uint16_t length,
                    uint8_t* out, size_t cap);

// One servo's goal in the family's units: position in steps, speed in
// steps/s (> 0), acceleration in steps/s^2 (> 0).
struct GoalCommand {
  uint8_t id;
  int32_t position;
  uint32_t speed;
  uint32_t acceleration;
};

// The per-tick goal SYNC_WRITE: STS writes Acceleration..Goal_Speed (41..47:
// ACC, position, time 0, speed, as SMS_STS SyncWritePosEx does); DXL writes
// Profile_Acceleration..Goal_Position (108..119). Speeds and accelerations
// round up to the register's unit and are at least one unit, so the servo's
// own profile is never slower than the one asked for (a 0 would mean "as
// fast as the servo can"), and capped at the register's largest value.
size_t encodeGoalSyncWrite(Family f, const GoalCommand* goals, uint8_t n, uint8_t* out, size_t cap);
// The register values encodeGoalSyncWrite sends for a speed / acceleration.
uint32_t speedRegisterValue(Family f, uint32_t steps_per_s);
uint32_t accelerationRegisterValue(Family f, uint32_t steps_per_s2);
// Steps/s for a joint speed in rad/s (the joint's vmax), rounded up.
uint32_t stepsPerSecond(float rad_per_s, uint16_t steps_per_turn);

}  // namespace servo_bus
}  // namespace wiiarm
