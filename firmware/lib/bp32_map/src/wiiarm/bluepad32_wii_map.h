// Bluepad32's gamepad view of a Wii Remote -> the remote's physical buttons
// (input_sample.h) and an InputSample. Pure, header-only, no Bluepad32
// include, so it is unit-tested on the host; the ESP32 layer static_asserts
// the bit values below against the real headers.
//
// Written against Bluepad32 4.2.0 as shipped in
// ricardoquesada/esp-idf-arduino-bluepad32-template @ c96e1b4 (2025-04-09,
// template 4.2.1):
//  - bit values: components/bluepad32/include/controller/uni_gamepad.h
//    (DPAD_UP=BIT(0), DPAD_DOWN=BIT(1), DPAD_RIGHT=BIT(2), DPAD_LEFT=BIT(3);
//     BUTTON_A..BUTTON_THUMB_R = BIT(0)..BIT(9);
//     MISC_BUTTON_SYSTEM, _SELECT, _START, _CAPTURE = BIT(0)..BIT(3));
//  - mapping: components/bluepad32/parser/uni_hid_parser_wii.c,
//    process_drm_ka() (accel mode, report 0x31) and
//    process_drm_k_horizontal() (sideways, 0x30) -- identical --, and
//    process_drm_k_vertical() (vertical, 0x30). Same as table 2.3 of
//    ../shared/research/bluepad32.md.
//
// Sideways/accel mode rotates the d-pad for a remote held sideways:
//   physical Up -> DPAD_LEFT, Down -> DPAD_RIGHT, Left -> DPAD_DOWN,
//   Right -> DPAD_UP; A -> BUTTON_X, B (trigger) -> BUTTON_Y,
//   1 -> BUTTON_A, 2 -> BUTTON_B; + -> START, - -> SELECT, Home -> SYSTEM.
// Vertical mode (connect holding +, no Nunchuk): d-pad as printed,
//   A -> BUTTON_B, B -> BUTTON_A, 1 -> BUTTON_X, 2 -> BUTTON_Y.
// Nunchuk attached (report 0x32, process_drm_ke(); Bluepad32 forces the
//   vertical mode): d-pad as printed, A -> BUTTON_B, B -> BUTTON_A,
//   1 -> BUTTON_SHOULDER_L, 2 -> BUTTON_SHOULDER_R; the Nunchuk's C and Z
//   take BUTTON_X / BUTTON_Y (not remote buttons: ignored here).
// Report 0x35 (accel + extension, asked for when A is held with a Nunchuk)
//   is not decoded by Bluepad32 4.2.0 (process_drm_kae only logs): its
//   reports carry no buttons and no accelerometer -- unless the ESP32 layer's
//   report filter decodes it (wii_reports.h), in the 0x32 layout plus the
//   accelerometer: layoutWithFilter().
#pragma once

#include <cstdint>

#include "wiiarm/input_sample.h"

namespace wiiarm {
namespace bp32 {

// uni_gamepad.h values (checked against the real enum in firmware/src/esp32).
constexpr uint8_t kDpadUp = 1u << 0;
constexpr uint8_t kDpadDown = 1u << 1;
constexpr uint8_t kDpadRight = 1u << 2;
constexpr uint8_t kDpadLeft = 1u << 3;

constexpr uint16_t kButtonA = 1u << 0;
constexpr uint16_t kButtonB = 1u << 1;
constexpr uint16_t kButtonX = 1u << 2;
constexpr uint16_t kButtonY = 1u << 3;
constexpr uint16_t kButtonShoulderL = 1u << 4;
constexpr uint16_t kButtonShoulderR = 1u << 5;
constexpr uint16_t kButtonTriggerL = 1u << 6;
constexpr uint16_t kButtonTriggerR = 1u << 7;
constexpr uint16_t kButtonThumbL = 1u << 8;
constexpr uint16_t kButtonThumbR = 1u << 9;

constexpr uint16_t kMiscSystem = 1u << 0;
constexpr uint16_t kMiscSelect = 1u << 1;
constexpr uint16_t kMiscStart = 1u << 2;
constexpr uint16_t kMiscCapture = 1u << 3;

// Which of Bluepad32's Wii Remote layouts the reports use. Sideways covers
// both the default mode (report 0x30) and accel mode (0x31): same mapping.
// kNunchuk: report 0x32. kUndecoded: report 0x35, nothing usable.
enum class WiiLayout : uint8_t { kSidewaysOrAccel = 0, kVertical = 1, kNunchuk = 2, kUndecoded = 3 };

// uni_controller_subtype_t values for Wii devices (controller/uni_controller.h;
// checked against the real enum in firmware/src/esp32).
constexpr int kSubtypeNone = 0;
constexpr int kSubtypeWiimoteHorizontal = 1;
constexpr int kSubtypeWiimoteVertical = 2;
constexpr int kSubtypeWiimoteAccel = 3;
constexpr int kSubtypeWiimoteNunchuk = 4;
constexpr int kSubtypeWiimoteNunchukAccel = 6;  // 5 is CONTROLLER_SUBTYPE_UNUSED_00

// Wii Remote data reporting modes (wiibrew "Data Reporting"; Bluepad32's
// wii_report_type_t).
constexpr uint8_t kReportCore = 0x30;          // buttons
constexpr uint8_t kReportCoreAccel = 0x31;     // buttons + accelerometer
constexpr uint8_t kReportCoreExt8 = 0x32;      // buttons + 8 extension bytes (Nunchuk)
constexpr uint8_t kReportCoreAccelExt16 = 0x35;

// The report mode in use on a connection, from the subtype Bluepad32 gave
// the remote when it connected (wii_fsm_assign_device) and whether the
// ESP32 layer asked for accelerometer reports (0x31) itself afterwards.
constexpr uint8_t reportInUse(int subtype, bool accel_requested) {
  if (accel_requested) return kReportCoreAccel;
  switch (subtype) {
    case kSubtypeWiimoteAccel: return kReportCoreAccel;
    case kSubtypeWiimoteNunchuk: return kReportCoreExt8;
    case kSubtypeWiimoteNunchukAccel: return kReportCoreAccelExt16;
    default: return kReportCore;  // horizontal, vertical, not yet known
  }
}

// The button layout of the reports of that mode.
constexpr WiiLayout layoutOf(uint8_t report, int subtype) {
  switch (report) {
    case kReportCoreAccel: return WiiLayout::kSidewaysOrAccel;  // process_drm_ka: always sideways
    case kReportCoreExt8: return WiiLayout::kNunchuk;
    case kReportCoreAccelExt16: return WiiLayout::kUndecoded;
    default:  // 0x30: process_drm_k follows the parser's mode
      return subtype == kSubtypeWiimoteVertical ? WiiLayout::kVertical : WiiLayout::kSidewaysOrAccel;
  }
}

// The layout when the ESP32 layer's report filter (wii_reports.h) decodes
// the reports Bluepad32 cannot: 0x35 then reads like 0x32 (with the
// accelerometer).
constexpr WiiLayout layoutWithFilter(uint8_t report, int subtype) {
  return report == kReportCoreAccelExt16 ? WiiLayout::kNunchuk : layoutOf(report, subtype);
}

// A connected remote that has been silent this long gets its report mode
// requested again, and again every kReprobeEveryMs while it stays silent:
// Bluepad32 ignores unrequested status reports (an extension plugged in,
// process_req_status) and does not re-send the mode, after which a remote
// stops reporting (wiibrew: "the application should reset the reporting
// mode"). Sending the 4-byte mode request to a healthy remote is harmless.
constexpr uint32_t kSilenceReprobeMs = 500;
constexpr uint32_t kReprobeEveryMs = 1000;

// dpad(), buttons(), miscButtons() of a Bluepad32 Controller -> Button bits.
constexpr uint16_t wiiButtons(uint8_t dpad, uint16_t buttons, uint16_t misc,
                              WiiLayout layout = WiiLayout::kSidewaysOrAccel) {
  uint16_t out = 0;
  if (layout == WiiLayout::kSidewaysOrAccel) {
    if (dpad & kDpadLeft) out |= kBtnUp;
    if (dpad & kDpadRight) out |= kBtnDown;
    if (dpad & kDpadDown) out |= kBtnLeft;
    if (dpad & kDpadUp) out |= kBtnRight;
    if (buttons & kButtonX) out |= kBtnA;
    if (buttons & kButtonY) out |= kBtnB;
    if (buttons & kButtonA) out |= kBtnOne;
    if (buttons & kButtonB) out |= kBtnTwo;
  } else if (layout == WiiLayout::kVertical || layout == WiiLayout::kNunchuk) {
    if (dpad & kDpadUp) out |= kBtnUp;
    if (dpad & kDpadDown) out |= kBtnDown;
    if (dpad & kDpadLeft) out |= kBtnLeft;
    if (dpad & kDpadRight) out |= kBtnRight;
    if (buttons & kButtonB) out |= kBtnA;
    if (buttons & kButtonA) out |= kBtnB;
    if (layout == WiiLayout::kVertical) {
      if (buttons & kButtonX) out |= kBtnOne;
      if (buttons & kButtonY) out |= kBtnTwo;
    } else {
      if (buttons & kButtonShoulderL) out |= kBtnOne;
      if (buttons & kButtonShoulderR) out |= kBtnTwo;
    }
  } else {
    return 0;  // kUndecoded: Bluepad32 fills nothing in
  }
  if (misc & kMiscStart) out |= kBtnPlus;
  if (misc & kMiscSelect) out |= kBtnMinus;
  if (misc & kMiscSystem) out |= kBtnHome;
  return out;
}

// Bluepad32 reports Wii accelerometer values as raw 10-bit counts minus
// 0x200 (process_drm_ka); anything outside int16 is clamped.
constexpr int16_t clampAccel(int32_t v) {
  return v > 32767 ? int16_t(32767) : (v < -32768 ? int16_t(-32768) : static_cast<int16_t>(v));
}

// What the ESP32 layer reads from the Controller after BP32.update().
struct GamepadSnapshot {
  bool connected = false;
  bool has_data = false;  // Controller::hasData(): a report since the previous update()
  uint8_t dpad = 0;
  uint16_t buttons = 0;
  uint16_t misc = 0;
  int32_t accel[3] = {0, 0, 0};
  // Sticks -512..511 with y DOWN positive (HID), triggers 0..1023
  // (axisX()..axisRY(), brake(), throttle()); a Nunchuk's stick is axisRX/RY.
  int32_t axis_x = 0, axis_y = 0, axis_rx = 0, axis_ry = 0;
  int32_t brake = 0, throttle = 0;
  int model = 0;  // Controller::getModel()
};

// Per-connection state the sample needs beyond one snapshot. Reset it when a
// remote connects (value-initialise).
struct LinkMemory {
  bool seen_data = false;         // a report arrived on this connection
  bool accel_seen = false;        // a report carried accelerometer data
  uint32_t last_report_ms = 0;
};

// Builds the InputSample for one tick. Until the first report of a
// connection the snapshot is ignored: Bluepad32's Controller keeps the data
// of the previous connection (nothing clears it on disconnect), so a button
// held when the remote went away would otherwise appear held on the new
// connection. Accelerometer data is "valid" once a report with a non-zero
// vector arrived on this connection: in sideways mode Bluepad32 zeroes the
// controller struct before every report (init_report), while in accel mode
// gravity alone puts ~100 counts on some axis.
inline InputSample makeRemoteSample(const GamepadSnapshot& g, LinkMemory& mem, uint32_t now_ms,
                                     WiiLayout layout = WiiLayout::kSidewaysOrAccel) {
  InputSample s;
  if (!g.connected) {
    mem = LinkMemory{};
    return s;
  }
  s.connected = true;
  s.device = InputDevice::kWiiRemote;
  s.fresh = g.has_data;
  if (g.has_data) {
    mem.seen_data = true;
    mem.last_report_ms = now_ms;
    if (g.accel[0] != 0 || g.accel[1] != 0 || g.accel[2] != 0) mem.accel_seen = true;
  }
  if (!mem.seen_data) return s;  // stale data of an earlier connection
  s.buttons = wiiButtons(g.dpad, g.buttons, g.misc, layout);
  if (layout == WiiLayout::kNunchuk) {
    // Bluepad32's Nunchuk stick: axis_rx/ry, +-128 x 4, y down positive.
    s.device = InputDevice::kWiiNunchuk;
    if (g.buttons & kButtonX) s.buttons |= kBtnC;
    if (g.buttons & kButtonY) s.buttons |= kBtnZ;
    s.axes[kAxisLX] = clampAxis(g.axis_rx);
    s.axes[kAxisLY] = clampAxis(-g.axis_ry);
  }
  s.accel_valid = mem.accel_seen;
  for (int i = 0; i < 3; ++i) s.accel[i] = mem.accel_seen ? clampAccel(g.accel[i]) : int16_t(0);
  s.last_report_ms = mem.last_report_ms;
  return s;
}

// When to request the report mode again on a connected remote: silent for
// kSilenceReprobeMs since its last report (or since it connected, if none
// came), and kReprobeEveryMs since the previous request. last_probe_ms: time
// of the previous request on this connection.
constexpr bool reprobeDue(uint32_t now_ms, const LinkMemory& mem, uint32_t connected_ms, uint32_t last_probe_ms) {
  return static_cast<int32_t>(now_ms - (mem.seen_data ? mem.last_report_ms : connected_ms)) >=
             static_cast<int32_t>(kSilenceReprobeMs) &&
         static_cast<int32_t>(now_ms - last_probe_ms) >= static_cast<int32_t>(kReprobeEveryMs);
}

}  // namespace bp32
}  // namespace wiiarm
