// What the teleop core knows about the input device: one sample per control
// tick, in the device's own terms (physical buttons, raw accelerometer
// counts, stick axes). The hardware layer translates Bluepad32's gamepad
// bits into these (Bluepad32 rotates the d-pad and renames A/B/1/2 in
// sideways and accel modes, see ../shared/research/bluepad32.md section 2.3).
//
// The shape is agreed between the input-device and the telemetry work: the
// per-tick telemetry input record carries every field but last_report_ms
// (as the age of the latest report), so a replay feeds the firmware exactly
// this sample again (console/telemetry.h).
#pragma once

#include <cstdint>

namespace wiiarm {

enum Button : uint16_t {
  kBtnUp = 1u << 0,     // d-pad, as printed on the remote held pointing forward
  kBtnDown = 1u << 1,
  kBtnLeft = 1u << 2,
  kBtnRight = 1u << 3,
  kBtnA = 1u << 4,
  kBtnB = 1u << 5,      // trigger underneath
  kBtnOne = 1u << 6,
  kBtnTwo = 1u << 7,
  kBtnPlus = 1u << 8,
  kBtnMinus = 1u << 9,
  kBtnHome = 1u << 10,
};
constexpr int kButtonCount = 11;
// "up", "down", ..., "home" for bit i < kButtonCount (telemetry dictionary).
const char* buttonName(int bit);

enum class InputDevice : uint8_t {
  kNone = 0,        // nothing connected
  kWiiRemote = 1,   // Wii Remote alone (buttons, accelerometer)
  kWiiNunchuk = 2,  // Wii Remote with a Nunchuk plugged in (+ stick, C/Z, Nunchuk accel)
  kGamepad = 3,     // a standard Bluetooth gamepad through Bluepad32
};
constexpr int kInputDeviceCount = 4;
const char* inputDeviceName(InputDevice d);  // "none", "wii_remote", "wii_nunchuk", "gamepad"

constexpr int kInputAxes = 6;

struct RemoteSample {
  bool connected = false;
  bool fresh = false;         // a report arrived since the previous tick
  bool accel_valid = false;   // Wii Remote accelerometer data present (accel mode only)
  InputDevice device = InputDevice::kNone;
  uint32_t buttons = 0;       // device-specific bits (Wii: Button above)
  int16_t accel[3] = {0, 0, 0};  // Wii Remote raw counts centred at 0, ~100 counts per g
  // Sticks and triggers, device-specific, signed, full scale +-511
  // (Nunchuk: stick x, y in axes[0..1]).
  int16_t axes[kInputAxes] = {0, 0, 0, 0, 0, 0};
  uint32_t last_report_ms = 0;   // time of the latest report (same clock as tick)
};

}  // namespace wiiarm
