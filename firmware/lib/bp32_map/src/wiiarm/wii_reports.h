// The Wii Remote's own HID reports, as wiibrew documents them, for the two
// things Bluepad32 4.2.0 does not do (its parser is
// components/bluepad32/parser/uni_hid_parser_wii.c of the template @ c96e1b4):
//
//  1. Report 0x35 (core buttons + accelerometer + 16 extension bytes) is
//     requested when A is held with a Nunchuk, but process_drm_kae() only
//     logs "not supported yet": tilt and the Nunchuk's stick can never be
//     read together. decodeDataReport() decodes it (and 0x32, which
//     Bluepad32 rejects unless it found the Nunchuk itself at connection and
//     the remote is in vertical mode).
//  2. A Nunchuk plugged in or out while connected sends an unrequested status
//     report (0x20, extension bit); process_req_status() ignores it and never
//     sets the report mode again, after which the remote stops reporting
//     (wiibrew: "the application should reset the reporting mode").
//     WiiExtensionPort runs the extension's handshake (wiibrew "Extension
//     Controllers": write 0x55 to 0xA400F0, 0x00 to 0xA400FB, read the 6
//     identifier bytes at 0xA400FA) and asks for the report mode again.
//
// Pure and portable (no Bluepad32 include): the ESP32 layer wraps
// Bluepad32's Wii report parser with a filter built on these
// (firmware/src/esp32/wii_report_filter.cpp) and copies decoded reports into
// Bluepad32's gamepad fields in the layout Bluepad32 itself uses for report
// 0x32 (bluepad32_wii_map.h, WiiLayout::kNunchuk), so everything after it
// is unchanged. Small and self-contained so it can be offered upstream.
//
// Byte layouts (report id first, the 0xA1/0xA2 transaction byte stripped
// for input reports, as Bluepad32 passes them):
//   core buttons BB BB: byte 0: 01 Left, 02 Right, 04 Down, 08 Up, 10 Plus;
//                       byte 1: 01 Two, 02 One, 04 B, 08 A, 10 Minus, 80 Home
//   0x20 status  20 BB BB LF 00 00 VV          LF bit 1: an extension is connected
//   0x21 read    21 BB BB SE AA AA DD*16       S: size-1 (high nibble), E: error
//   0x22 ack     22 BB BB RR EE                RR: output report acknowledged, EE: error
//   0x30         30 BB BB
//   0x31         31 BB BB AA AA AA             accelerometer, LSBs in the button bytes
//   0x32         32 BB BB EE*8
//   0x35         35 BB BB AA AA AA EE*16
//   Nunchuk (unencrypted after the handshake) SX SY AX AY AZ BT:
//     BT bit 0: Z, bit 1: C (0 = pressed), bits 2..7: accelerometer LSBs.
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/bluepad32_wii_map.h"

namespace wiiarm {
namespace bp32 {

constexpr uint8_t kReportStatus = 0x20;
constexpr uint8_t kReportReadData = 0x21;
constexpr uint8_t kReportAck = 0x22;

constexpr uint8_t kOutDataMode = 0x12;
constexpr uint8_t kOutWriteMemory = 0x16;
constexpr uint8_t kOutReadMemory = 0x17;
constexpr uint8_t kOutStatusRequest = 0x15;

// Bluepad32's gamepad fields one Wii report fills (uni_gamepad_t's
// dpad/buttons/misc_buttons/accel/axis_rx/axis_ry).
struct WiiGamepadFields {
  uint8_t dpad = 0;
  uint16_t buttons = 0;
  uint16_t misc = 0;
  int32_t accel[3] = {0, 0, 0};
  int32_t axis_rx = 0;
  int32_t axis_ry = 0;
};

// The accelerometer of reports 0x31/0x35 exactly as process_drm_ka() reads
// it: 10-bit x, 9-bit y and z, minus 0x200.
inline void decodeAccel(const uint8_t* r, int32_t out[3]) {
  out[0] = static_cast<int32_t>((r[3] << 2) | ((r[1] >> 5) & 0x3)) - 0x200;
  out[1] = static_cast<int32_t>((r[4] << 2) | ((r[2] >> 4) & 0x2)) - 0x200;
  out[2] = static_cast<int32_t>((r[5] << 2) | ((r[2] >> 5) & 0x2)) - 0x200;
}

// Core buttons and Nunchuk bytes into the fields, in the layout of
// process_drm_ke() (vertical d-pad; A -> BUTTON_B, B -> BUTTON_A, 1/2 ->
// shoulders; C -> BUTTON_X, Z -> BUTTON_Y; stick x4, y inverted).
inline void nunchukLayoutFields(const uint8_t* bb, const uint8_t* ext, WiiGamepadFields& g) {
  if (bb[0] & 0x01) g.dpad |= kDpadLeft;
  if (bb[0] & 0x02) g.dpad |= kDpadRight;
  if (bb[0] & 0x04) g.dpad |= kDpadDown;
  if (bb[0] & 0x08) g.dpad |= kDpadUp;
  if (bb[1] & 0x04) g.buttons |= kButtonA;
  if (bb[1] & 0x08) g.buttons |= kButtonB;
  if (bb[1] & 0x02) g.buttons |= kButtonShoulderL;
  if (bb[1] & 0x01) g.buttons |= kButtonShoulderR;
  if (bb[1] & 0x80) g.misc |= kMiscSystem;
  if (bb[1] & 0x10) g.misc |= kMiscSelect;
  if (bb[0] & 0x10) g.misc |= kMiscStart;
  g.axis_rx = (static_cast<int32_t>(ext[0]) - 0x80) * 4;
  g.axis_ry = -(static_cast<int32_t>(ext[1]) - 0x80) * 4;
  if (!(ext[5] & 0x02)) g.buttons |= kButtonX;  // C, active low
  if (!(ext[5] & 0x01)) g.buttons |= kButtonY;  // Z
}

// Reports 0x32 and 0x35 with a Nunchuk: true and the fields, or false (not
// one of them, or too short).
inline bool decodeNunchukReport(const uint8_t* r, size_t len, WiiGamepadFields& g) {
  g = WiiGamepadFields{};
  if (len >= 9 && r[0] == kReportCoreExt8) {
    nunchukLayoutFields(r + 1, r + 3, g);
    return true;
  }
  if (len >= 12 && r[0] == kReportCoreAccelExt16) {
    nunchukLayoutFields(r + 1, r + 6, g);
    decodeAccel(r, g.accel);
    return true;
  }
  return false;
}

// Output reports (with the 0xA2 transaction byte, as
// uni_hid_device_send_intr_report() takes them).
struct WiiOutReport {
  uint8_t bytes[23] = {};
  uint8_t len = 0;
};
// Byte 2 of a data-mode request (wiibrew "Data Reporting"): 0x04 asks for a
// report at every sampling even when nothing changed. Bluepad32 sends 0x00
// (uni_hid_parser_wii_request_report_type), so a remote lying still with no
// button held reports nothing, which the arm then takes for a lost remote.
constexpr uint8_t kDataModeContinuous = 0x04;

// Every data-mode request the ESP32 layer sends is built here: continuous,
// no rumble bit (as Bluepad32's own; a running rumble pulse ends early).
inline WiiOutReport dataModeReport(uint8_t mode) {
  WiiOutReport o;
  o.bytes[0] = 0xA2;
  o.bytes[1] = kOutDataMode;
  o.bytes[2] = kDataModeContinuous;
  o.bytes[3] = mode;
  o.len = 4;
  return o;
}
inline WiiOutReport writeRegisterReport(uint32_t address, uint8_t value) {
  WiiOutReport o;
  o.bytes[0] = 0xA2;
  o.bytes[1] = kOutWriteMemory;
  o.bytes[2] = 0x04;  // control registers, not EEPROM
  o.bytes[3] = static_cast<uint8_t>(address >> 16);
  o.bytes[4] = static_cast<uint8_t>(address >> 8);
  o.bytes[5] = static_cast<uint8_t>(address);
  o.bytes[6] = 1;     // one byte; the report always carries 16
  o.bytes[7] = value;
  o.len = 23;
  return o;
}
inline WiiOutReport readRegisterReport(uint32_t address, uint16_t size) {
  WiiOutReport o;
  o.bytes[0] = 0xA2;
  o.bytes[1] = kOutReadMemory;
  o.bytes[2] = 0x04;
  o.bytes[3] = static_cast<uint8_t>(address >> 16);
  o.bytes[4] = static_cast<uint8_t>(address >> 8);
  o.bytes[5] = static_cast<uint8_t>(address);
  o.bytes[6] = static_cast<uint8_t>(size >> 8);
  o.bytes[7] = static_cast<uint8_t>(size);
  o.len = 8;
  return o;
}

constexpr uint32_t kRegExtInit1 = 0xA400F0;  // write 0x55
constexpr uint32_t kRegExtInit2 = 0xA400FB;  // write 0x00: the extension talks unencrypted
constexpr uint32_t kRegExtId = 0xA400FA;     // 6 identifier bytes; a Nunchuk: .. .. A4 20 00 00

// What the filter does with one input report.
enum class WiiVerdict : uint8_t {
  kForward = 0,  // Bluepad32's parser handles it as before
  kDecoded,      // decoded here (fields set): Bluepad32's parser must not see it
  kConsumed,     // an ack or a memory read reply: nobody else's business
  kStatus,       // a status report: Bluepad32 may see it, but it is no data
};

// The extension port of one connected remote: hot-plug handshake and the
// report mode that then carries what is plugged in. Runs on the BTstack
// thread (the filter calls it for every input report).
class WiiExtensionPort {
 public:
  enum class Ext : uint8_t { kNone = 0, kHandshake, kNunchuk, kOther };
  static constexpr uint32_t kRetryMs = 300;  // no reply to a handshake step for this long: again
  static constexpr uint8_t kMaxTries = 3;

  // A connection: whether Bluepad32 found a Nunchuk plugged in at connection
  // (its subtype says so), and whether accelerometer reports are wanted.
  void begin(bool nunchuk_at_connection, bool accel) {
    ext_ = nunchuk_at_connection ? Ext::kNunchuk : Ext::kNone;
    accel_ = accel;
    step_ = 0;
    tries_ = 0;
  }
  Ext extension() const { return ext_; }
  bool nunchuk() const { return ext_ == Ext::kNunchuk; }

  // The report mode that carries what is plugged in.
  uint8_t reportMode() const {
    if (ext_ == Ext::kNunchuk) return accel_ ? kReportCoreAccelExt16 : kReportCoreExt8;
    return accel_ ? kReportCoreAccel : kReportCore;
  }

  // One input report (r[0] is its id). *send: an output report to send now
  // (len 0: none). fields: set when the verdict is kDecoded.
  WiiVerdict onReport(const uint8_t* r, size_t len, uint32_t now_ms, WiiGamepadFields& fields, WiiOutReport* send) {
    send->len = 0;
    if (len == 0) return WiiVerdict::kForward;
    switch (r[0]) {
      case kReportStatus: {
        if (len < 4) return WiiVerdict::kForward;
        const bool plugged = (r[3] & 0x02) != 0;
        const bool known = ext_ != Ext::kNone;
        if (plugged && !known) {
          ext_ = Ext::kHandshake;
          tries_ = 0;
          startHandshake(now_ms, send);
        } else if (!plugged && known) {
          ext_ = Ext::kNone;
          step_ = 0;
          *send = dataModeReport(reportMode());
        } else if (ext_ != Ext::kHandshake) {
          // Nothing changed, but any status report stops the data reports
          // until the mode is set again.
          *send = dataModeReport(reportMode());
        }
        return WiiVerdict::kStatus;
      }
      case kReportAck:
        // Never forwarded once the filter is installed: Bluepad32's set-up
        // is over by then (its FSM reached LED_UPDATED before the device
        // was ready), yet its process_req_return() restarts the whole
        // set-up on an error ack to a memory write (state WII_FSM_SETUP,
        // and it asks for its own, non-continuous report mode again), and
        // every forwarded report reaches the Arduino side as an
        // all-released data report. A late or repeated ack of ours, an ack
        // of another output report or a short one: consumed, nothing done.
        if (step_ == 0 || len < 5 || r[3] != kOutWriteMemory) return WiiVerdict::kConsumed;
        if (r[4] != 0) {
          giveUp(send);
        } else if (step_ == 1) {
          step_ = 2;
          since_ms_ = now_ms;
          *send = writeRegisterReport(kRegExtInit2, 0x00);
        } else if (step_ == 2) {
          step_ = 3;
          since_ms_ = now_ms;
          *send = readRegisterReport(kRegExtId, 6);
        }
        return WiiVerdict::kConsumed;
      case kReportReadData:
        // Likewise: Bluepad32 reads memory only during its set-up.
        if (step_ != 3 || len < 12 || r[4] != 0x00 || r[5] != 0xFA) return WiiVerdict::kConsumed;
        if (r[3] & 0x0F) {
          giveUp(send);
        } else {
          step_ = 0;
          ext_ = (r[10] == 0x00 && r[11] == 0x00) ? Ext::kNunchuk : Ext::kOther;
          *send = dataModeReport(reportMode());
        }
        return WiiVerdict::kConsumed;
      case kReportCoreExt8:
      case kReportCoreAccelExt16:
        if (ext_ != Ext::kNunchuk) return WiiVerdict::kForward;
        return decodeNunchukReport(r, len, fields) ? WiiVerdict::kDecoded : WiiVerdict::kForward;
      default:
        return WiiVerdict::kForward;
    }
  }

  // The remote went silent (the link re-probes it): a handshake step whose
  // reply never came is tried again, at most kMaxTries times, then given
  // up (the remote then reports without the extension). Else *send holds
  // the mode request for what is plugged in.
  void onSilence(uint32_t now_ms, WiiOutReport* send) {
    send->len = 0;
    if (ext_ != Ext::kHandshake) {
      *send = dataModeReport(reportMode());
      return;
    }
    if (static_cast<int32_t>(now_ms - since_ms_) < static_cast<int32_t>(kRetryMs)) return;
    if (++tries_ >= kMaxTries) {
      giveUp(send);
      return;
    }
    startHandshake(now_ms, send);
  }

 private:
  void startHandshake(uint32_t now_ms, WiiOutReport* send) {
    step_ = 1;
    since_ms_ = now_ms;
    *send = writeRegisterReport(kRegExtInit1, 0x55);
  }
  void giveUp(WiiOutReport* send) {
    step_ = 0;
    ext_ = Ext::kOther;  // plugged in, but not one we read: buttons and tilt only
    *send = dataModeReport(reportMode());
  }

  Ext ext_ = Ext::kNone;
  bool accel_ = true;
  uint8_t step_ = 0;  // handshake: 1 init written, 2 encryption off written, 3 id requested
  uint8_t tries_ = 0;
  uint32_t since_ms_ = 0;
};

}  // namespace bp32
}  // namespace wiiarm
