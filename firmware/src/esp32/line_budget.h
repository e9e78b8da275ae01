// How many bytes a UART can take right now without blocking, from the bytes
// written and the time since. The ESP-IDF UART driver keeps written data in
// a ring buffer that also stores a header item with every write; the line
// drains the data at baud/10 bytes per second, and a write's header leaves
// the ring when its data does. The model: data queued = written - drained
// (drained at the line rate, rounded down, fractions of a byte kept), plus
// one header per write whose data is not all on the wire yet, at most
// kMaxWrites of them. It never under-estimates what the ring holds (headers
// leave no later than modelled; the 128-byte hardware FIFO is not counted),
// so a write of room() bytes never has to wait for ring-buffer space.
// Pure and header-only: tested on the host
// (tests/native/test_servo_out/test_line_budget.cpp).
#pragma once

#include <cstddef>
#include <cstdint>

namespace wiiarm {
namespace esp32 {

class LineBudget {
 public:
  static constexpr uint32_t kMaxWrites = 16;

  // capacity: modelled ring-buffer bytes allowed in use; per_write: the
  // ring's overhead for one write (header item and alignment).
  LineBudget(uint32_t capacity, uint32_t per_write) : capacity_(capacity), per_write_(per_write) {}

  void start(uint32_t baud, uint64_t now_us) {
    bytes_per_s_ = baud / 10;  // 8N1: 10 bits a byte
    written_ = drained_ = 0;
    count_ = 0;
    drained_to_us_ = now_us;
  }

  // Data bytes the next write may carry now.
  size_t room(uint64_t now_us) {
    drain(now_us);
    if (count_ >= kMaxWrites) return 0;
    const uint64_t used = (written_ - drained_) + uint64_t(count_ + 1) * per_write_;
    return used >= capacity_ ? 0u : static_cast<size_t>(capacity_ - used);
  }

  // A write of n data bytes went to the driver (n <= room()).
  void spend(size_t n) {
    if (n == 0) return;
    written_ += n;
    if (count_ < kMaxWrites) ends_[(first_ + count_++) % kMaxWrites] = written_;
  }

  uint32_t queuedData() const { return static_cast<uint32_t>(written_ - drained_); }
  uint32_t writesInFlight() const { return count_; }

 private:
  void drain(uint64_t now_us) {
    if (now_us < drained_to_us_) return;  // clock not monotonic: keep the backlog
    if (written_ == drained_ || bytes_per_s_ == 0) {
      drained_to_us_ = now_us;  // an idle line banks no bandwidth
    } else {
      const uint64_t gone = (now_us - drained_to_us_) * bytes_per_s_ / 1000000u;
      if (gone >= written_ - drained_) {
        drained_ = written_;
        drained_to_us_ = now_us;
      } else if (gone > 0) {
        drained_ += gone;
        // Advance by the time those bytes took, rounded up: the fraction of
        // a byte still on the wire stays counted.
        drained_to_us_ += (gone * 1000000u + bytes_per_s_ - 1) / bytes_per_s_;
      }
    }
    while (count_ > 0 && ends_[first_] <= drained_) {
      first_ = (first_ + 1) % kMaxWrites;
      --count_;
    }
  }

  uint32_t capacity_;
  uint32_t per_write_;
  uint32_t bytes_per_s_ = 0;
  uint64_t written_ = 0;  // data bytes since start()
  uint64_t drained_ = 0;  // of those, on the wire
  uint64_t ends_[kMaxWrites] = {};  // written_ at the end of each write in flight
  uint32_t first_ = 0;
  uint32_t count_ = 0;
  uint64_t drained_to_us_ = 0;
};

}  // namespace esp32
}  // namespace wiiarm
