// Which controllers the ESP32 link takes, and when it can tell. Pure,
// header-only, no Bluepad32 include, unit-tested on the host; the ESP32
// layer static_asserts the class values against the real enum.
//
// Two facts decide it, and they become known at different times
// (Bluepad32 4.2.0 as in esp-idf-arduino-bluepad32-template @ c96e1b4):
//  - the model (Controller::getModel(), from VID/PID): cached by the
//    connect callback (Controller::onConnected fetches the properties that
//    arduino_on_device_ready filled in), so it is right at once;
//  - the class (Controller::getClass(), i.e. _data.klass): part of the
//    report data, copied only when a report arrived (Bluepad32::update ->
//    arduino_get_controller_data). At the connect callback it is 0
//    (UNI_CONTROLLER_CLASS_NONE) on a slot never used, or the previous
//    connection's class: a DualShock 4 is ready before its first report
//    (uni_hid_parser_ds4.c), so reading isGamepad() there refused every
//    pad on its first connection.
// So the model is decided at the connection and the class after the first
// report of that connection (the parser sets it in every report: the Wii
// parser's init_report makes it GAMEPAD, a Balance Board report
// BALANCE_BOARD; the DS4 parser GAMEPAD). Until then nothing of the device
// reaches the arm (makeRemoteSample/makeGamepadSample ignore the snapshot
// before the first report as well).
#pragma once

#include <cstdint>

#include "wiiarm/bluepad32_gamepad_map.h"

namespace wiiarm {
namespace bp32 {

// uni_controller_class_t (controller/uni_controller.h; checked against the
// real enum in firmware/src/esp32).
constexpr int kClassNone = 0;
constexpr int kClassGamepad = 1;
constexpr int kClassMouse = 2;
constexpr int kClassKeyboard = 3;
constexpr int kClassBalanceBoard = 4;

enum class DeviceKind : uint8_t { kRefused = 0, kWiiRemote, kGamepad };

// From the model alone: a Wii device (its subtype and class say later
// whether it is a remote) or one of the standard gamepads.
constexpr DeviceKind kindOfModel(int model) {
  return model == kModelWii ? DeviceKind::kWiiRemote
                            : (isStandardGamepad(model) ? DeviceKind::kGamepad : DeviceKind::kRefused);
}

// One connection's admission: the model at connect(), the class at the
// first report. keep() false: disconnect the device.
class DeviceAdmission {
 public:
  // The connect callback. false: refuse it now (the model is not one we take).
  bool connect(int model) {
    kind_ = kindOfModel(model);
    class_checked_ = false;
    return kind_ != DeviceKind::kRefused;
  }
  void disconnect() {
    kind_ = DeviceKind::kRefused;
    class_checked_ = false;
  }

  // Every poll after BP32.update(): has_data = Controller::hasData(),
  // klass = Controller::getClass(). Before the first report the class is
  // not this device's and is not looked at.
  bool keep(bool has_data, int klass) {
    if (kind_ == DeviceKind::kRefused) return false;
    if (!has_data || class_checked_) return true;
    class_checked_ = true;
    // Both kinds report as gamepads; a Wii Balance Board (a Wii model)
    // reports BALANCE_BOARD, a touchpad's virtual device MOUSE.
    if (klass != kClassGamepad) {
      kind_ = DeviceKind::kRefused;
      return false;
    }
    return true;
  }

  DeviceKind kind() const { return kind_; }
  bool gamepad() const { return kind_ == DeviceKind::kGamepad; }
  // The class has been seen and fits.
  bool confirmed() const { return class_checked_ && kind_ != DeviceKind::kRefused; }

 private:
  DeviceKind kind_ = DeviceKind::kRefused;
  bool class_checked_ = false;
};

}  // namespace bp32
}  // namespace wiiarm
