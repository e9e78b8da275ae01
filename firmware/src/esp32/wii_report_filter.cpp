#include "wii_report_filter.h"

#include <atomic>

#include <esp_timer.h>

extern "C" {
// This header has no extern "C" guard of its own (Bluepad32 4.2.0).
#include <parser/uni_hid_parser_wii.h>
}

#include "wiiarm/wii_reports.h"

// bp32_map mirrors the report ids; here the compiler checks them.
static_assert(wiiarm::bp32::kReportCoreExt8 == WII_REPORT_TYPE_KE, "uni_hid_parser_wii.h");
static_assert(wiiarm::bp32::kReportCoreAccelExt16 == WII_REPORT_TYPE_KAE, "uni_hid_parser_wii.h");

namespace wiiarm {
namespace esp32 {

namespace {

using ParseFn = void (*)(uni_hid_device_t*, const uint8_t*, uint16_t);

// One remote at a time (bluepad32_remote_link.h), so one filter state.
uni_hid_device_t* g_device = nullptr;
ParseFn g_bluepad32_parser = nullptr;
bp32::WiiExtensionPort g_port;
uni_gamepad_t g_last{};  // the last data report's fields
std::atomic<int> g_mode{-1};

uint32_t nowMs() { return static_cast<uint32_t>(esp_timer_get_time() / 1000); }

void send(uni_hid_device_t* d, const bp32::WiiOutReport& out) {
  if (out.len == 0) return;
  uni_hid_device_send_intr_report(d, out.bytes, out.len);
  if (out.bytes[1] == bp32::kOutDataMode) g_mode.store(out.bytes[3]);
}

void filterReport(uni_hid_device_t* d, const uint8_t* report, uint16_t len) {
  if (d != g_device || g_bluepad32_parser == nullptr) return;  // cannot happen: installed on d only
  bp32::WiiGamepadFields f;
  bp32::WiiOutReport out;
  uni_gamepad_t& gp = d->controller.gamepad;  // Bluepad32's init_report() has zeroed it
  switch (g_port.onReport(report, len, nowMs(), f, &out)) {
    case bp32::WiiVerdict::kForward:
      g_bluepad32_parser(d, report, len);
      g_last = gp;
      break;
    case bp32::WiiVerdict::kDecoded:
      gp.dpad = f.dpad;
      gp.buttons = f.buttons;
      gp.misc_buttons = static_cast<uint8_t>(f.misc);
      for (int i = 0; i < 3; ++i) gp.accel[i] = f.accel[i];
      gp.axis_rx = f.axis_rx;
      gp.axis_ry = f.axis_ry;
      gp.brake = kDecodedMarker;
      g_last = gp;
      break;
    case bp32::WiiVerdict::kStatus:
      g_bluepad32_parser(d, report, len);  // it may still want it (and ignores it once connected)
      gp = g_last;
      break;
    case bp32::WiiVerdict::kConsumed:
      gp = g_last;
      break;
  }
  send(d, out);
}

}  // namespace

uint8_t installWiiReportFilter(uni_hid_device_t* d, bool nunchuk, bool accel) {
  if (!wiiReportFilterInstalled(d)) {
    g_device = d;
    g_bluepad32_parser = d->report_parser.parse_input_report;
    d->report_parser.parse_input_report = &filterReport;
    g_port.begin(nunchuk, accel);
    g_last = uni_gamepad_t{};
  }
  const uint8_t mode = g_port.reportMode();
  // Right after Bluepad32's own request (flags 0x00, on-change only): the
  // same mode, continuous (bp32::dataModeReport).
  send(d, bp32::dataModeReport(mode));
  return mode;
}

bool wiiReportFilterInstalled(const uni_hid_device_t* d) {
  return d != nullptr && d == g_device && d->report_parser.parse_input_report == &filterReport;
}

void wiiReportFilterOnSilence(uni_hid_device_t* d, uint32_t now_ms) {
  if (!wiiReportFilterInstalled(d)) return;
  bp32::WiiOutReport out;
  g_port.onSilence(now_ms, &out);
  send(d, out);
}

int wiiReportFilterMode() { return g_mode.load(); }

}  // namespace esp32
}  // namespace wiiarm
