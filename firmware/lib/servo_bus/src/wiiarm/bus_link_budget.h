// What one control tick's bus traffic costs at a baud rate: the goal
// SYNC_WRITE, the SYNC_READ of every servo's present position and its
// replies, and one round-robin READ (load, voltage or temperature of one
// servo) and its reply, with each reply's return delay (Return_Delay_Time,
// 2 us a unit: STS default 250 = 500 us, LeRobot sets 0). 10 bits a byte
// (8N1). Integer arithmetic only; a later `status` shows it.
#pragma once

#include <cstdint>

#include "wiiarm/bus_registers.h"

namespace wiiarm {
namespace servo_bus {

struct TickTraffic {
  uint8_t servos = 6;
  uint16_t read_bytes = 2;         // per servo in the SYNC_READ (Present_Position: STS 2, DXL 4)
  uint16_t round_robin_bytes = 2;  // the one READ's data (0: none)
  uint8_t return_delay = 0;        // the register's value, 2 us a unit
};

struct LinkBudget {
  uint32_t tx_bytes = 0;  // host -> servos
  uint32_t rx_bytes = 0;  // servos -> host (without the echo of tx on one wire)
  uint32_t replies = 0;   // status packets, each after a return delay
  uint32_t us = 0;        // line time incl. return delays, rounded up
};

// Bytes of the packets themselves (the encoders' lengths, no stuffing).
uint32_t goalSyncWriteBytes(Family f, uint8_t servos);
uint32_t syncReadBytes(Family f, uint8_t servos);
uint32_t readBytes(Family f);
uint32_t statusBytes(Family f, uint16_t data_bytes);

uint32_t lineMicros(uint32_t bytes, uint32_t baud);  // rounded up; 0 baud -> UINT32_MAX
LinkBudget tickBudget(Family f, uint32_t baud, const TickTraffic& t);

}  // namespace servo_bus
}  // namespace wiiarm
