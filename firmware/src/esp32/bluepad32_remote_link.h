// RemoteLink over Bluepad32's Arduino API: one input device at a time, a
// Wii Remote (with or without a Nunchuk) or a standard gamepad.
//
// Written against the Arduino API in ricardoquesada/esp-idf-arduino-bluepad32-template
// @ c96e1b4 (template 4.2.1 = Bluepad32 4.2.0 + BTstack 1.6.2 + Arduino core 3.2):
// components/bluepad32_arduino/include/ArduinoBluepad32.h, ArduinoController.h,
// arduino_platform.h. Needs >= 4.2.0 for BP32.setup(..., startScanning) and
// arduino_get_internal_hid_device().
//
// - Callbacks fire inside BP32.update(), which poll() calls: everything here
//   runs on the Arduino task; only the accel-mode probe (below) runs on the
//   BTstack thread, and talks back through atomics.
// - Kept: Wii Remotes (getModel() == CONTROLLER_TYPE_WiiController, and not
//   a Wii U Pro / Classic / Balance Board / uDraw) and the standard gamepads
//   (bp32::isStandardGamepad: DualShock 4, DualSense, Switch Pro, Xbox
//   Wireless); anything else, or a second device, is disconnected. The
//   model is decided at the connection, the class (gamepad, not Balance
//   Board or mouse) after the first report: Bluepad32 fills it in only with
//   report data (bp32::DeviceAdmission). The
//   pairing lockout (allowNewConnections) is Bluepad32's scanning switch, so
//   it applies to every device alike.
// - LEDs and rumble go out only on change: Bluepad32 queues them (16 deep,
//   dropped when full) and sends them with the device's next report. A pad
//   without player LEDs but with a light bar (DualShock 4) shows the
//   pattern as a colour (bp32::lightbarColour); one with neither (Xbox) only
//   rumbles. Each only if its properties say it can.
// - A Nunchuk: the Wii report filter (wii_report_filter.h) decodes tilt
//   and stick together (report 0x35) and handles plugging it in or out
//   while connected; the sample then names the device kWiiNunchuk.
// - Accelerometer mode: the probe forces it (WIIARM_BP32_FORCE_ACCEL, default
//   on, UNVERIFIED on hardware); holding A while the remote connects does the
//   same through Bluepad32 itself. Buttons are decoded with the layout of the
//   report mode actually in use (0x30 sideways or vertical, 0x31, 0x32 with a
//   Nunchuk: bp32::layoutOf).
// - The snapshot is ignored until the first report of each connection
//   (Bluepad32 keeps the previous connection's buttons), and a remote that
//   goes silent gets its report mode requested again (bp32::reprobeDue).
// - Never forgets Bluetooth keys.
#pragma once

#include <cstdint>

#include <Bluepad32.h>

#include "wiiarm/bluepad32_admission.h"
#include "wiiarm/bluepad32_wii_map.h"
#include "wiiarm/hal.h"

#ifndef WIIARM_BP32_FORCE_ACCEL
#define WIIARM_BP32_FORCE_ACCEL 1
#endif

namespace wiiarm {
namespace esp32 {

class Bluepad32RemoteLink : public RemoteLink {
 public:
  explicit Bluepad32RemoteLink(Clock& clock) : clock_(clock) {}

  // Registers the callbacks. start_scanning: accept new remotes right away
  // (the pair button was held); the application decides later through
  // allowNewConnections(). Already paired remotes can always reconnect.
  void begin(bool start_scanning);

  InputSample poll(uint32_t now_ms) override;
  void setLeds(uint8_t mask) override;
  void rumble(uint16_t duration_ms) override;
  void allowNewConnections(bool allow) override;

 private:
  // How long after a connection the LEDs wait for the accel-mode probe.
  static constexpr uint32_t kProbeWaitMs = 300;

  void onConnected(ControllerPtr ctl);
  void onDisconnected(ControllerPtr ctl);
  void drop(uint32_t now_ms);

  Clock& clock_;
  ControllerPtr ctl_ = nullptr;
  bp32::DeviceAdmission admission_;  // model at the connection, class at the first report
  bool gamepad_ = false;  // ctl_ is a standard gamepad, not a Wii Remote
  uint16_t caps_ = 0;     // ControllerProperties::flags of ctl_ (rumble, player LEDs, light bar)
  bool connect_pending_ = false;  // ctl_ just connected: probe and LEDs not settled yet
  uint32_t connected_ms_ = 0;
  bp32::LinkMemory memory_{};

  uint32_t last_probe_ms_ = 0;  // previous report-mode request on this connection

  uint8_t leds_wanted_ = 0;
  int16_t leds_sent_ = -1;  // -1: nothing sent on this connection
  uint32_t rumble_until_ms_ = 0;

  bool scan_known_ = false;
  bool scanning_ = false;
};

}  // namespace esp32
}  // namespace wiiarm
