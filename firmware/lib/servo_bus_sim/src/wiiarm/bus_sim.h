// A simulated bus line of SimServos of one family: the host's bytes go in
// (write), each complete instruction packet is decoded as a real servo
// would (header, length, checksum or CRC, stuffing; PING, READ, WRITE,
// SYNC_WRITE, SYNC_READ; broadcast), and the addressed servos' status
// packets come out byte-exact (read) once their time has come: the
// instruction's own bytes on the line at the baud rate, then each reply's
// return delay, the replies of a SYNC_READ one after the other. Time is
// the caller's microsecond clock, so tests and the twin run it by events.
// Faults: a missing servo, corrupted replies, a noisy line (bits flipped
// in the replies at a seeded rate), plus each servo's own (bus_sim_servo.h).
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/bus_registers.h"
#include "wiiarm/bus_sim_servo.h"

namespace wiiarm {
namespace servo_bus {

struct SimBusCounts {
  uint32_t instructions = 0;     // valid instruction packets decoded
  uint32_t checksum_errors = 0;  // packets dropped for their checksum / CRC
  uint32_t dropped_bytes = 0;    // bytes skipped looking for a header
  uint32_t replies = 0;          // status packets sent
  uint32_t reply_bytes = 0;      // their bytes (queued; read() hands them out)
  uint32_t overflow_bytes = 0;   // reply bytes lost to a full output queue
};

class SimBus {
 public:
  static constexpr int kMaxServos = 12;
  static constexpr size_t kOutBytes = 1024;

  SimBus(Family f, uint32_t baud) : family_(f), baud_(baud) {}
  Family family() const { return family_; }

  SimServo* add(uint8_t id, int32_t position);  // nullptr when full
  SimServo* servo(uint8_t id);                  // by its current id
  int count() const { return count_; }
  SimServo& at(int i) { return servos_[i]; }

  // The host transmits n bytes starting at now_us (after what it sent before).
  void write(const uint8_t* data, size_t n, uint32_t now_us);
  // Reply bytes on the line by now_us (at most cap); the rest stay queued.
  size_t read(uint8_t* out, size_t cap, uint32_t now_us);
  size_t pending() const { return out_len_; }
  // When the last queued reply byte will have been sent (now_us when none).
  uint32_t idleAt(uint32_t now_us) const;
  // Moves every servo to now_us.
  void advance(uint32_t now_us);

  // Flips one random bit in a reply byte with probability per_mille / 1000.
  void setNoise(uint16_t per_mille, uint32_t seed) { noise_ = per_mille; rng_ = seed ? seed : 1u; }
  const SimBusCounts& counts() const { return counts_; }

 private:
  Family family_;
  uint32_t baud_;
  SimServo servos_[kMaxServos];
  int count_ = 0;
  uint8_t in_[300] = {};
  size_t in_len_ = 0;
  // Times in 0.1 us on a 64-bit clock extended from the caller's 32-bit
  // microseconds (wrap-safe differences).
  uint64_t clock_ = 0;
  uint32_t last_now_us_ = 0;
  bool clock_started_ = false;
  uint64_t line_free_ = 0;   // when the host's last byte ends
  uint64_t reply_free_ = 0;  // when the last queued reply byte ends
  // Output queue: bytes with the time each has been sent completely.
  uint8_t out_[kOutBytes] = {};
  uint64_t out_time_[kOutBytes] = {};
  size_t out_head_ = 0, out_len_ = 0;
  uint64_t last_step_ = 0;
  uint16_t noise_ = 0;
  uint32_t rng_ = 1;
  SimBusCounts counts_;

  uint64_t tick(uint32_t now_us);  // the extended clock at now_us, 0.1 us
  uint64_t byteTime() const { return baud_ ? (100000000ull + baud_ - 1) / baud_ : 0; }
  // >0: an instruction of that many bytes at in_[0] (executed); 0: need more; -1: none here.
  int tryInstruction(uint64_t end);
  void execute(uint8_t id, uint8_t instruction, const uint8_t* params, size_t n, uint64_t end);
  void reply(SimServo& s, uint8_t error, const uint8_t* data, uint16_t n, uint64_t* start);
  uint32_t random();
};

}  // namespace servo_bus
}  // namespace wiiarm
