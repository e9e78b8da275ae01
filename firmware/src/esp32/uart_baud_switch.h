// A servo-line baud change that never waits on the control task.
//
// The bytes already in the UART's 128-byte TX FIFO must leave at the old
// rate (a Mini SSC frame shifted out half at 2400 and half at 9600 is
// garbage the board may take for a position). Serial2.flush() waits for
// that: up to ~0.5 s at 2400 baud, on the control task. Instead the switch
// is deferred until a time model says the line is idle, and what the
// application writes meanwhile is held here, in order, and goes out at the
// new rate once the switch is made (nothing lost, nothing reordered; what
// does not fit in the hold buffer is dropped whole and counted, like a
// frame the FIFO cannot take).
//
// Time model: every write of n bytes at t keeps the line busy until
// max(busy, t) + n byte times (10 bits a byte, 8N1); the switch waits two
// byte times more (the shift register and rounding). It only over-estimates
// how long the line is busy while the UART runs at the modelled rate.
// Pure and header-only: tested on the host
// (tests/native/test_servo_out/test_uart_baud_switch.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace wiiarm {
namespace esp32 {

// What the switch needs of the UART (Serial2 on the ESP32, a model in the tests).
class UartTx {
 public:
  virtual ~UartTx() = default;
  virtual size_t room() = 0;  // bytes the TX FIFO takes now without waiting
  virtual void write(const uint8_t* data, size_t len) = 0;  // len <= room()
  virtual void setBaud(uint32_t baud) = 0;                    // must not wait
};

class UartBaudSwitch {
 public:
  static constexpr size_t kHoldBytes = 256;  // > a tick's worth at 9600 baud and 100 Hz (~10 bytes)
  static constexpr uint32_t kGuardBytes = 2;

  void start(uint32_t baud, uint64_t now_us) {
    baud_ = baud;
    pending_ = 0;
    busy_until_us_ = now_us;
    held_ = 0;
  }
  uint32_t baud() const { return baud_; }
  uint32_t pendingBaud() const { return pending_; }
  bool switching() const { return pending_ != 0; }

  // n bytes went into the FIFO at now_us.
  void sent(size_t n, uint64_t now_us) {
    if (n == 0 || baud_ == 0) return;
    const uint64_t from = busy_until_us_ > now_us ? busy_until_us_ : now_us;
    busy_until_us_ = from + byteTimesUs(n, baud_);
  }

  // A new rate asked for; the current one again cancels a pending change.
  void request(uint32_t baud) {
    if (baud == 0) return;
    pending_ = baud == baud_ ? 0 : baud;
  }

  // The old rate's bytes are all on the wire: make the switch now.
  bool due(uint64_t now_us) const {
    return pending_ != 0 && now_us >= busy_until_us_ + byteTimesUs(kGuardBytes, baud_);
  }
  // The UART now runs at the pending rate; returns it.
  uint32_t complete(uint64_t now_us) {
    baud_ = pending_;
    pending_ = 0;
    busy_until_us_ = now_us;
    return baud_;
  }

  // Writes must queue behind held bytes (switching, or held bytes left).
  bool mustHold() const { return pending_ != 0 || held_ > 0; }
  // Holds a whole write; false (nothing held) if it does not fit.
  bool hold(const uint8_t* data, size_t n) {
    if (n > kHoldBytes - held_) return false;
    std::memcpy(held_bytes_ + held_, data, n);
    held_ += n;
    return true;
  }
  size_t held() const { return held_; }
  const uint8_t* heldData() const { return held_bytes_; }
  // The first n held bytes were written to the UART.
  void release(size_t n) {
    if (n >= held_) {
      held_ = 0;
      return;
    }
    std::memmove(held_bytes_, held_bytes_ + n, held_ - n);
    held_ -= n;
  }

  // ---- the port's three calls, over a UartTx ----

  // A write: straight into the FIFO if it fits and nothing is queued ahead
  // of it, else held behind a baud change. false: dropped whole (count it).
  bool write(UartTx& tx, const uint8_t* data, size_t len, uint64_t now_us) {
    service(tx, now_us);
    if (mustHold()) return hold(data, len);
    if (tx.room() < len) return false;
    tx.write(data, len);
    sent(len, now_us);
    return true;
  }
  void setBaud(UartTx& tx, uint32_t baud, uint64_t now_us) {
    request(baud);
    service(tx, now_us);
  }
  // Makes a due switch and sends held bytes as far as the FIFO takes them;
  // call it every loop, so both happen even when nothing else is written.
  void service(UartTx& tx, uint64_t now_us) {
    if (due(now_us)) tx.setBaud(complete(now_us));
    if (switching()) return;
    while (held_ > 0) {
      const size_t room = tx.room();
      if (room == 0) return;
      const size_t n = held_ < room ? held_ : room;
      tx.write(held_bytes_, n);
      sent(n, now_us);
      release(n);
    }
  }

  static uint64_t byteTimesUs(uint64_t n, uint32_t baud) {
    return baud == 0 ? 0 : (n * 10u * 1000000u + baud - 1) / baud;  // rounded up
  }

 private:
  uint32_t baud_ = 0;
  uint32_t pending_ = 0;
  uint64_t busy_until_us_ = 0;
  uint8_t held_bytes_[kHoldBytes] = {};
  size_t held_ = 0;
};

}  // namespace esp32
}  // namespace wiiarm
