// Faults a device's loop meets, on purpose, so the loop-health counters
// (status, telemetry health records) can be seen to count:
//  - SlowRemote: every n-th control tick takes `us` microseconds longer (a
//    Bluetooth stack that holds the CPU): overruns and late ticks;
//  - LossyPort: a console port that claims room it does not have (as an
//    ESP32 UART driver's availableForWrite can) and drops what does not fit
//    the real port behind it: dropped console bytes;
//  - DroppingSerial: a servo line that drops every n-th write: dropped
//    servo bytes.
#pragma once

#include <unistd.h>

#include <cstdint>

#include "twin_clock.h"
#include "wiiarm/hal.h"

namespace wiiarm::twin {

class SlowRemote final : public RemoteLink {
 public:
  SlowRemote(RemoteLink& inner, TwinClock& clock, uint32_t every, uint32_t us)
      : inner_(inner), clock_(clock), every_(every), us_(us) {}
  InputSample poll(uint32_t now_ms) override {
    if (every_ && ++polls_ % every_ == 0) {
      if (clock_.realtime())
        usleep(us_);
      else
        clock_.advanceUs(us_);  // the tick's own run takes this long
    }
    return inner_.poll(now_ms);
  }
  void setLeds(uint8_t m) override { inner_.setLeds(m); }
  void rumble(uint16_t ms) override { inner_.rumble(ms); }
  void allowNewConnections(bool a) override { inner_.allowNewConnections(a); }

 private:
  RemoteLink& inner_;
  TwinClock& clock_;
  uint32_t every_, us_;
  uint32_t polls_ = 0;
};

class LossyPort final : public TextPort {
 public:
  explicit LossyPort(TextPort& inner) : inner_(inner) {}
  int read() override { return inner_.read(); }
  void write(const char* d, size_t n) override {
    const size_t room = inner_.writable();
    const size_t k = n < room ? n : room;
    if (k) inner_.write(d, k);
    dropped_ += static_cast<uint32_t>(n - k);
  }
  size_t writable() override { return 4096; }  // the lie
  uint32_t droppedBytes() const override { return dropped_ + inner_.droppedBytes(); }

 private:
  TextPort& inner_;
  uint32_t dropped_ = 0;
};

class DroppingSerial final : public ServoSerial {
 public:
  DroppingSerial(ServoSerial& inner, uint32_t every) : inner_(inner), every_(every) {}
  void write(const uint8_t* d, size_t n) override {
    if (every_ && ++writes_ % every_ == 0) {
      dropped_ += static_cast<uint32_t>(n);
      return;
    }
    inner_.write(d, n);
  }
  void setBaud(uint32_t b) override { inner_.setBaud(b); }
  uint32_t droppedBytes() const override { return dropped_ + inner_.droppedBytes(); }

 private:
  ServoSerial& inner_;
  uint32_t every_;
  uint32_t writes_ = 0;
  uint32_t dropped_ = 0;
};

}  // namespace wiiarm::twin
