// What each servo *channel* was last sent, and when -- kept per channel, not
// per slot, so that reconfiguring the outputs (a calibration, another
// channel for a joint) never forgets what a physical servo was told. (Where
// a servo's command stands and how fast it may move is the governor's,
// firmware/lib/governor.) The outputs send only the
// channels that changed and -- when the serial line cannot carry every
// change in one tick -- the most stale ones first. A channel that has to
// wait keeps its old send stamp and therefore moves to the front: round
// robin, none starves.
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/servo_frame.h"

namespace wiiarm {

class SendTracker {
 public:
  // Channels remembered: every slot of two complete servo maps (a remap
  // keeps the old channels' state too) and room to spare.
  static constexpr int kChannels = 2 * kServoSlots + 2;

  // Nothing sent yet (start-up, another output kind, or the board was
  // power-cycled): every valid slot counts as changed.
  void reset();
  bool changed(uint8_t channel, uint16_t value) const;
  void markSent(uint8_t channel, uint16_t value);
  // The slots of `candidates` (bit i = slot i, on channel channels[i]),
  // most stale first (never sent before anything sent; then oldest send
  // first; ties by slot index). Returns how many were written to out.
  int order(uint8_t candidates, const uint8_t channels[kServoSlots], uint8_t out[kServoSlots]) const;

 private:
  struct Entry {
    bool used = false;
    uint8_t channel = 0;
    bool sent = false;
    uint16_t value = 0;
    uint32_t stamp = 0;  // 0: never sent
    uint32_t touched = 0;  // for eviction: least recently used goes first
  };
  const Entry* find(uint8_t channel) const;
  Entry& entry(uint8_t channel);  // found or (re)allocated
  void restamp();

  Entry entries_[kChannels] = {};
  uint32_t next_stamp_ = 1;
  uint32_t clock_ = 0;
};

// Byte budget of a serial line per control tick, with the unused part of a
// tick carried over (capped), so slow lines still make progress: at 2400 baud
// a 10 ms tick carries 2.4 bytes, less than one 3-byte Mini SSC command.
class SerialBudget {
 public:
  // bits_per_byte: 10 for 8N1. max_command_bytes: the largest single command,
  // the most the carry-over may add on top of one tick's worth. The carried
  // credit survives a configure() with the same line speed and period.
  void configure(uint32_t baud, uint32_t period_us, uint16_t max_command_bytes,
                 uint8_t bits_per_byte = 10);
  void reset();          // drop the carry-over
  size_t refill();       // once per tick; returns whole bytes available now
  void spend(size_t bytes);
  size_t perTickBytes() const;

 private:
  // Units: bit-microseconds (baud * period_us per tick), exact in integers.
  uint64_t per_tick_ = 0;
  uint64_t per_byte_ = 10000000;
  uint64_t cap_ = 0;
  uint64_t credit_ = 0;
};

// Whole bytes a line carries in one period (no carry-over): the figure to
// reason with (9600 baud, 10 ms, 8N1 -> 9 bytes, i.e. three Mini SSC servos).
size_t serialBytesPerPeriod(uint32_t baud, uint32_t period_us, uint8_t bits_per_byte = 10);

}  // namespace wiiarm
