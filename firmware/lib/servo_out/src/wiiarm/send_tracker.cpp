#include "wiiarm/send_tracker.h"

namespace wiiarm {

void SendTracker::reset() {
  for (Entry& e : entries_) e = Entry{};
  next_stamp_ = 1;
  clock_ = 0;
}

const SendTracker::Entry* SendTracker::find(uint8_t channel) const {
  for (const Entry& e : entries_)
    if (e.used && e.channel == channel) return &e;
  return nullptr;
}

SendTracker::Entry& SendTracker::entry(uint8_t channel) {
  ++clock_;
  Entry* victim = nullptr;
  for (Entry& e : entries_) {
    if (e.used && e.channel == channel) {
      e.touched = clock_;
      return e;
    }
    if (!e.used) {
      if (!victim || victim->used) victim = &e;
    } else if (!victim || (victim->used && e.touched < victim->touched)) {
      victim = &e;
    }
  }
  // A channel no servo map has used for the longest time is forgotten: its
  // next command goes out, as at start-up.
  *victim = Entry{};
  victim->used = true;
  victim->channel = channel;
  victim->touched = clock_;
  return *victim;
}

bool SendTracker::changed(uint8_t channel, uint16_t value) const {
  const Entry* e = find(channel);
  return e == nullptr || !e->sent || e->value != value;
}

void SendTracker::markSent(uint8_t channel, uint16_t value) {
  Entry& e = entry(channel);
  e.sent = true;
  e.value = value;
  e.stamp = next_stamp_++;
  if (next_stamp_ == 0) restamp();
}

void SendTracker::restamp() {
  // 2^32 sends (years at 100 Hz): restart the stamps keeping their order.
  uint32_t next = 1;
  for (;;) {
    Entry* oldest = nullptr;
    for (Entry& e : entries_)
      if (e.used && e.sent && e.stamp >= next && (!oldest || e.stamp < oldest->stamp)) oldest = &e;
    // Stamps already renumbered are < next; the remaining ones are all >= next.
    if (!oldest) break;
    oldest->stamp = next++;
  }
  next_stamp_ = next;
}

int SendTracker::order(uint8_t candidates, const uint8_t channels[kServoSlots], uint8_t out[kServoSlots]) const {
  uint32_t stamp[kServoSlots] = {};
  int n = 0;
  for (int i = 0; i < kServoSlots; ++i) {
    if (!(candidates & (1u << i))) continue;
    const Entry* e = find(channels[i]);
    stamp[i] = e && e->sent ? e->stamp : 0;
    out[n++] = static_cast<uint8_t>(i);
  }
  // Insertion sort by stamp (stable: equal stamps, i.e. never sent, keep slot order).
  for (int a = 1; a < n; ++a) {
    const uint8_t s = out[a];
    int b = a - 1;
    while (b >= 0 && stamp[out[b]] > stamp[s]) {
      out[b + 1] = out[b];
      --b;
    }
    out[b + 1] = s;
  }
  return n;
}

void SerialBudget::configure(uint32_t baud, uint32_t period_us, uint16_t max_command_bytes,
                             uint8_t bits_per_byte) {
  const uint64_t per_tick = static_cast<uint64_t>(baud) * period_us;
  const uint64_t per_byte = static_cast<uint64_t>(bits_per_byte == 0 ? 10 : bits_per_byte) * 1000000u;
  if (per_tick != per_tick_ || per_byte != per_byte_) credit_ = 0;  // another line: start afresh
  per_tick_ = per_tick;
  per_byte_ = per_byte;
  cap_ = per_tick_ + static_cast<uint64_t>(max_command_bytes) * per_byte_;
  if (credit_ > cap_) credit_ = cap_;
}

void SerialBudget::reset() { credit_ = 0; }

size_t SerialBudget::refill() {
  credit_ += per_tick_;
  if (credit_ > cap_) credit_ = cap_;
  return static_cast<size_t>(credit_ / per_byte_);
}

void SerialBudget::spend(size_t bytes) {
  const uint64_t cost = static_cast<uint64_t>(bytes) * per_byte_;
  credit_ = cost >= credit_ ? 0 : credit_ - cost;
}

size_t SerialBudget::perTickBytes() const { return static_cast<size_t>(per_tick_ / per_byte_); }

size_t serialBytesPerPeriod(uint32_t baud, uint32_t period_us, uint8_t bits_per_byte) {
  const uint64_t bits_x1e6 = static_cast<uint64_t>(baud) * period_us;
  return static_cast<size_t>(bits_x1e6 / (static_cast<uint64_t>(bits_per_byte == 0 ? 10 : bits_per_byte) * 1000000u));
}

}  // namespace wiiarm
