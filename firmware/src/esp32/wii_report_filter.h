// A filter in front of Bluepad32's Wii report parser, for what Bluepad32
// 4.2.0 does not do (bp32_map's wii_reports.h has the logic and its tests):
// decode report 0x35 (tilt and the Nunchuk at once) and 0x32 after a
// hot-plug, and run the extension handshake when a Nunchuk is plugged in or
// out while connected, so the remote keeps reporting.
//
// How: the uni_hid_device_t's report_parser.parse_input_report pointer is
// swapped for ours (no Bluepad32 source is patched); everything the filter
// does not handle goes to Bluepad32's own parser unchanged. Reports the
// filter decodes are written into Bluepad32's gamepad fields in the layout
// of its own 0x32 decoding, with kDecodedMarker in the otherwise unused
// `brake` field so the Arduino side knows the layout of exactly that data.
// Status reports, acks and memory replies carry no data: the last data is
// put back, so Bluepad32 does not hand the Arduino side an all-released
// report for them; acks and replies never reach Bluepad32's parser (an
// error ack would restart its set-up).
//
// BTstack thread only (uni_hid_device_t may not be touched elsewhere): the
// probe (bluepad32_remote_link.cpp) installs it and calls onSilence().
// UNVERIFIED on hardware, like the probe it extends.
#pragma once

#include <cstdint>

#include <uni.h>

namespace wiiarm {
namespace esp32 {

// In gamepad.brake of a report the filter decoded (a Wii Remote has no brake).
constexpr int32_t kDecodedMarker = 0x5A35;

// Installs the filter on a Wii Remote's device once per connection (a
// second call on the same connection changes nothing) and asks for the
// report mode of what is plugged in, continuous (every data-mode request
// goes out through bp32::dataModeReport, never Bluepad32's on-change one).
// nunchuk: Bluepad32 found one at connection; accel: accelerometer reports
// are wanted. Returns the report mode asked for.
uint8_t installWiiReportFilter(uni_hid_device_t* d, bool nunchuk, bool accel);
bool wiiReportFilterInstalled(const uni_hid_device_t* d);
// The remote is silent: retries a handshake step that got no reply, or asks
// for the report mode again (sends it itself).
void wiiReportFilterOnSilence(uni_hid_device_t* d, uint32_t now_ms);
// The report mode the filter last asked for (-1: none yet); any thread.
int wiiReportFilterMode();

}  // namespace esp32
}  // namespace wiiarm
