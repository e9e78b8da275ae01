// The twin's console made to look like an ESP32's UART0 (twin option
// --boot-noise): before the first protocol line the chip's boot output
// (the ROM loader's lines, garbled because they come at 115200 while the
// console runs at 230400, the bootloader's and ESP-IDF's log lines,
// Bluepad32's and BTstack's banner), and while running an ESP-IDF or
// Arduino log line between protocol lines now and then. ESP-IDF's error
// lines start with "E (", which a careless host would take for an event
// ("E {...}"). The host tools must skip all of it (tests/host/test_boot_noise.py).
//
// Noise is written only where a protocol line starts (after a '\n' of the
// application's output), as the firmware's own output is line-buffered by
// the console; on a real board a log line from another task can also land
// inside a protocol line, which the low log levels of sdkconfig.defaults
// make rare.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "wiiarm/hal.h"

namespace wiiarm::twin {

class Esp32ConsoleNoise final : public TextPort {
 public:
  explicit Esp32ConsoleNoise(TextPort& inner) : inner_(inner) {}

  int read() override { return inner_.read(); }
  size_t writable() override { return inner_.writable(); }
  uint32_t droppedBytes() const override { return inner_.droppedBytes(); }

  void write(const char* data, size_t len) override {
    if (len == 0) return;
    if (!booted_) {
      booted_ = true;
      for (const char* line : kBoot) emit(line);
    } else if (at_line_start_ && ++lines_ % kEveryNthLine == 0) {
      emit(kRunning[(lines_ / kEveryNthLine) % (sizeof kRunning / sizeof kRunning[0])]);
    }
    inner_.write(data, len);
    at_line_start_ = data[len - 1] == '\n';
  }

 private:
  static constexpr uint32_t kEveryNthLine = 3;
  // The ROM loader at 115200 seen at 230400 (bytes >= 0x80 and controls;
  // no NUL, these are C strings),
  // then what comes at the console rate.
  static constexpr const char* kBoot[] = {
      "\xe0\x80\xf8\x01\x1e\xfe\x80\x86\x98\x06\xf8\x01\xe0\x80\r\n",
      "\x86\x80\xf8\xe6\x1e\x98\x01\xfe\x66\x80\x06\xf8\r\n",
      "W (31) boot.esp32: PRO CPU has been reset by WDT.\r\n",
      "I (29) boot: ESP-IDF v5.4.1 2nd stage bootloader\r\n",
      "I (457) cpu_start: Pro cpu start user code\r\n",
      "Bluepad32 (C) 2016-2025 Ricardo Quesada and contributors.\r\n",
      "Version: v4.2.0\r\n",
      "BTstack: Copyright (C) 2017 BlueKitchen GmbH.\r\n",
      "Version: v1.6.2\r\n",
      "[   612][E][Preferences.cpp:47] begin(): nvs_open failed: NOT_FOUND\r\n",
      "E (623) nvs: nvs_get_blob: ESP_ERR_NVS_NOT_FOUND\r\n",
      "\r\n",
      "I (701) wifi:\xff\xfe",  // cut off by a reset: no line end
      "\r\n",  // what the firmware writes first (SerialTextPort::begin) so its first line is clean
  };
  static constexpr const char* kRunning[] = {
      "E (10234) uart: uart_get_buffered_data_len(1327): uart driver error\r\n",
      "Wii: drm_kae not supported yet\n",
      "[ 20480][E][esp32-hal-uart.c:1024] uartWriteBuf(): TX timeout\r\n",
      "W (30211) BT_HCI: hci cmd send: disconnect: hdl 0x80, rsn:0x13\r\n",
      "Arduino: device cannot be found while processing pending request\n",
  };

  void emit(const char* line) { inner_.write(line, std::strlen(line)); }

  TextPort& inner_;
  bool booted_ = false;
  bool at_line_start_ = true;
  uint32_t lines_ = 0;
};

}  // namespace wiiarm::twin
