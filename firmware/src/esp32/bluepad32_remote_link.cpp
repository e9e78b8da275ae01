#include "bluepad32_remote_link.h"

#include <atomic>
#include <cstdint>

#include "wii_report_filter.h"
#include "wiiarm/bluepad32_admission.h"
#include "wiiarm/bluepad32_gamepad_map.h"

#include <arduino_platform.h>  // arduino_get_internal_hid_device() (4.2.0+), extern "C" inside
#include <btstack_run_loop.h>  // btstack_run_loop_execute_on_main_thread(), extern "C" inside
#include <esp_timer.h>

extern "C" {
// This header has no extern "C" guard of its own (Bluepad32 4.2.0).
#include <parser/uni_hid_parser_wii.h>
}

// bp32_map mirrors these values so it can be unit-tested without Bluepad32;
// here the compiler checks them against the real uni_gamepad.h.
static_assert(wiiarm::bp32::kDpadUp == DPAD_UP, "uni_gamepad.h DPAD_UP");
static_assert(wiiarm::bp32::kDpadDown == DPAD_DOWN, "uni_gamepad.h DPAD_DOWN");
static_assert(wiiarm::bp32::kDpadRight == DPAD_RIGHT, "uni_gamepad.h DPAD_RIGHT");
static_assert(wiiarm::bp32::kDpadLeft == DPAD_LEFT, "uni_gamepad.h DPAD_LEFT");
static_assert(wiiarm::bp32::kButtonA == BUTTON_A, "uni_gamepad.h BUTTON_A");
static_assert(wiiarm::bp32::kButtonB == BUTTON_B, "uni_gamepad.h BUTTON_B");
static_assert(wiiarm::bp32::kButtonX == BUTTON_X, "uni_gamepad.h BUTTON_X");
static_assert(wiiarm::bp32::kButtonY == BUTTON_Y, "uni_gamepad.h BUTTON_Y");
static_assert(wiiarm::bp32::kButtonShoulderL == BUTTON_SHOULDER_L, "uni_gamepad.h BUTTON_SHOULDER_L");
static_assert(wiiarm::bp32::kButtonShoulderR == BUTTON_SHOULDER_R, "uni_gamepad.h BUTTON_SHOULDER_R");
static_assert(wiiarm::bp32::kButtonTriggerL == BUTTON_TRIGGER_L, "uni_gamepad.h BUTTON_TRIGGER_L");
static_assert(wiiarm::bp32::kButtonTriggerR == BUTTON_TRIGGER_R, "uni_gamepad.h BUTTON_TRIGGER_R");
static_assert(wiiarm::bp32::kButtonThumbL == BUTTON_THUMB_L, "uni_gamepad.h BUTTON_THUMB_L");
static_assert(wiiarm::bp32::kButtonThumbR == BUTTON_THUMB_R, "uni_gamepad.h BUTTON_THUMB_R");
static_assert(wiiarm::bp32::kMiscCapture == MISC_BUTTON_CAPTURE, "uni_gamepad.h MISC_BUTTON_CAPTURE");
static_assert(wiiarm::bp32::kModelXBoxOne == Controller::CONTROLLER_TYPE_XBoxOneController, "ArduinoController.h");
static_assert(wiiarm::bp32::kModelPS4 == Controller::CONTROLLER_TYPE_PS4Controller, "ArduinoController.h");
static_assert(wiiarm::bp32::kModelWii == Controller::CONTROLLER_TYPE_WiiController, "ArduinoController.h");
static_assert(wiiarm::bp32::kModelSwitchPro == Controller::CONTROLLER_TYPE_SwitchProController, "ArduinoController.h");
static_assert(wiiarm::bp32::kModelPS5 == Controller::CONTROLLER_TYPE_PS5Controller, "ArduinoController.h");
static_assert(wiiarm::bp32::kMiscSystem == MISC_BUTTON_SYSTEM, "uni_gamepad.h MISC_BUTTON_SYSTEM");
static_assert(wiiarm::bp32::kMiscSelect == MISC_BUTTON_SELECT, "uni_gamepad.h MISC_BUTTON_SELECT");
static_assert(wiiarm::bp32::kMiscStart == MISC_BUTTON_START, "uni_gamepad.h MISC_BUTTON_START");
static_assert(wiiarm::bp32::kClassNone == UNI_CONTROLLER_CLASS_NONE, "uni_controller.h");
static_assert(wiiarm::bp32::kClassGamepad == UNI_CONTROLLER_CLASS_GAMEPAD, "uni_controller.h");
static_assert(wiiarm::bp32::kClassMouse == UNI_CONTROLLER_CLASS_MOUSE, "uni_controller.h");
static_assert(wiiarm::bp32::kClassKeyboard == UNI_CONTROLLER_CLASS_KEYBOARD, "uni_controller.h");
static_assert(wiiarm::bp32::kClassBalanceBoard == UNI_CONTROLLER_CLASS_BALANCE_BOARD, "uni_controller.h");
static_assert(wiiarm::bp32::kSubtypeNone == CONTROLLER_SUBTYPE_NONE, "uni_controller.h");
static_assert(wiiarm::bp32::kSubtypeWiimoteHorizontal == CONTROLLER_SUBTYPE_WIIMOTE_HORIZONTAL, "uni_controller.h");
static_assert(wiiarm::bp32::kSubtypeWiimoteVertical == CONTROLLER_SUBTYPE_WIIMOTE_VERTICAL, "uni_controller.h");
static_assert(wiiarm::bp32::kSubtypeWiimoteAccel == CONTROLLER_SUBTYPE_WIIMOTE_ACCEL, "uni_controller.h");
static_assert(wiiarm::bp32::kSubtypeWiimoteNunchuk == CONTROLLER_SUBTYPE_WIIMOTE_NUNCHUK, "uni_controller.h");
static_assert(wiiarm::bp32::kSubtypeWiimoteNunchukAccel == CONTROLLER_SUBTYPE_WIIMOTE_NUNCHUK_ACCEL,
              "uni_controller.h");
static_assert(wiiarm::bp32::kReportCore == WII_REPORT_TYPE_K, "uni_hid_parser_wii.h");
static_assert(wiiarm::bp32::kReportCoreAccel == WII_REPORT_TYPE_KA, "uni_hid_parser_wii.h");
static_assert(wiiarm::bp32::kReportCoreExt8 == WII_REPORT_TYPE_KE, "uni_hid_parser_wii.h");
static_assert(wiiarm::bp32::kReportCoreAccelExt16 == WII_REPORT_TYPE_KAE, "uni_hid_parser_wii.h");

namespace {

// ---------------------------------------------------------------------------
// Report-mode probe, on the BTstack thread (CPU0).
//
// Bluepad32 picks the Wii Remote's report mode once, from the buttons held
// while it connects (A: accel, report 0x31; +: vertical; none: sideways,
// 0x30 without accelerometer; a Nunchuk: 0x32, or 0x35 with A held). There
// is no Arduino API to change it, but the C parser exports
// uni_hid_parser_wii_set_mode() (uni_hid_parser_wii.h), and the report mode
// is one output report (the filter sends it). The uni_hid_device_t may only be touched from the
// BTstack thread (arduino_platform.h), hence
// btstack_run_loop_execute_on_main_thread(), the mechanism Bluepad32's own
// *_safe functions use (bt/uni_bt.c).
//
// The probe reads the subtype Bluepad32 chose, forces accelerometer reports
// where wanted (WIIARM_BP32_FORCE_ACCEL), installs the report filter and
// has it request the report mode that is then in use, with continuous
// reporting (bp32::dataModeReport; Bluepad32's own request is on-change
// only, so a remote lying still would look silent). It runs at each connection and again whenever a
// connected remote goes silent (bp32::reprobeDue): Bluepad32 ignores
// unrequested status reports and never re-sends the mode, after which a
// remote stops reporting.
//
// UNVERIFIED on hardware: set_mode(WII_MODE_ACCEL)'s own comment says "TODO:
// request Accel report. As it is, it doesn't work."; we request report 0x31
// ourselves right after, and the parser decodes 0x31 by report id
// (process_drm_ka) regardless of the mode. If a remote still sends no
// accelerometer data, connect it holding A (docs/hardware.md).
// ---------------------------------------------------------------------------

std::atomic<int> g_probe_idx{-1};        // Controller::index() to probe
std::atomic<bool> g_probe_done{false};   // the probe ran for the current connection
std::atomic<int> g_probe_subtype{-1};    // uni_controller_subtype_t seen, -1: unknown
std::atomic<int> g_report{-1};           // report mode in use (bp32::kReport*), -1: unknown
std::atomic<uint32_t> g_probes{0};       // probes run since boot
btstack_context_callback_registration_t g_probe_cb;

bool isWiiRemoteSubtype(int sub) {
  switch (sub) {
    case CONTROLLER_SUBTYPE_NONE:  // not determined: give it the benefit of the doubt
    case CONTROLLER_SUBTYPE_WIIMOTE_HORIZONTAL:
    case CONTROLLER_SUBTYPE_WIIMOTE_VERTICAL:
    case CONTROLLER_SUBTYPE_WIIMOTE_ACCEL:
    case CONTROLLER_SUBTYPE_WIIMOTE_NUNCHUK:
    case CONTROLLER_SUBTYPE_WIIMOTE_NUNCHUK_ACCEL:
      return true;
    default:  // Wii U Pro, Classic Controller, Balance Board, uDraw
      return false;
  }
}

void probeOnBtThread(void* /*context*/) {
  uni_hid_device_t* d = arduino_get_internal_hid_device(g_probe_idx.load());
  if (d != nullptr && d->controller_type == CONTROLLER_TYPE_WiiController) {
    const int sub = static_cast<int>(d->controller_subtype);
    if (isWiiRemoteSubtype(sub)) {
      if (wiiarm::esp32::wiiReportFilterInstalled(d)) {
        // A re-probe of a silent remote: a lost handshake reply is retried,
        // else the mode of what is plugged in is asked for again.
        wiiarm::esp32::wiiReportFilterOnSilence(d, static_cast<uint32_t>(esp_timer_get_time() / 1000));
      } else {
        bool accel = sub == CONTROLLER_SUBTYPE_WIIMOTE_ACCEL || sub == CONTROLLER_SUBTYPE_WIIMOTE_NUNCHUK_ACCEL;
#if WIIARM_BP32_FORCE_ACCEL
        if (!accel) uni_hid_parser_wii_set_mode(d, WII_MODE_ACCEL);  // also makes the parser light LED3
        accel = true;
#endif
        const bool nunchuk =
            sub == CONTROLLER_SUBTYPE_WIIMOTE_NUNCHUK || sub == CONTROLLER_SUBTYPE_WIIMOTE_NUNCHUK_ACCEL;
        // The filter decodes 0x35 (and 0x32), so a Nunchuk no longer costs
        // the tilt; it asks for the mode itself, continuous.
        wiiarm::esp32::installWiiReportFilter(d, nunchuk, accel);
      }
      g_report.store(wiiarm::esp32::wiiReportFilterMode());
    }
    g_probe_subtype.store(sub);
  }
  g_probes.fetch_add(1);
  g_probe_done.store(true);
}

void startProbe(int idx) {
  g_probe_done.store(false);
  g_probe_idx.store(idx);
  g_probe_cb.callback = &probeOnBtThread;
  g_probe_cb.context = nullptr;
  // Ignored by BTstack if still registered (a probe not run yet); the
  // callback reads the index from the atomic, so it then probes this one.
  btstack_run_loop_execute_on_main_thread(&g_probe_cb);
}

bool timeReached(uint32_t now, uint32_t t) { return static_cast<int32_t>(now - t) >= 0; }

}  // namespace

namespace wiiarm {
namespace esp32 {

void Bluepad32RemoteLink::begin(bool start_scanning) {
  // setup(onConnect, onDisconnect, startScanning): third argument since 4.2.0.
  BP32.setup([this](ControllerPtr c) { onConnected(c); }, [this](ControllerPtr c) { onDisconnected(c); },
             start_scanning);
  scan_known_ = true;
  scanning_ = start_scanning;
  BP32.enableVirtualDevice(false);  // DS4/DualSense touchpad-as-mouse: irrelevant, off
  BP32.enableBLEService(false);     // no phone-app GATT service
  // Deliberately no BP32.forgetBluetoothKeys(): paired remotes must reconnect after a reboot.
}

void Bluepad32RemoteLink::onConnected(ControllerPtr ctl) {
  if (ctl == nullptr) return;
  if (ctl_ != nullptr && ctl_ != ctl) {
    ctl->disconnect();  // one device at a time
    return;
  }
  // The model only: the class is read after the first report (bp32::DeviceAdmission).
  if (!admission_.connect(ctl->getModel())) {
    ctl->disconnect();  // neither a Wii device nor a pad with the standard layout
    return;
  }
  ctl_ = ctl;
  gamepad_ = admission_.gamepad();
  caps_ = ctl->getProperties().flags;
  connect_pending_ = true;
  connected_ms_ = clock_.millis();
  memory_ = bp32::LinkMemory{};  // the Controller's data is the previous connection's until it reports
  leds_sent_ = -1;
  rumble_until_ms_ = connected_ms_;
  g_probe_subtype.store(-1);
  g_report.store(-1);
  last_probe_ms_ = connected_ms_;
  if (gamepad_) {
    connect_pending_ = false;  // nothing to probe: LEDs may go out at once
    g_probe_done.store(true);
  } else {
    startProbe(ctl->index());
  }
}

void Bluepad32RemoteLink::onDisconnected(ControllerPtr ctl) {
  if (ctl != nullptr && ctl == ctl_) drop(clock_.millis());
}

void Bluepad32RemoteLink::drop(uint32_t /*now_ms*/) {
  ctl_ = nullptr;
  gamepad_ = false;
  admission_.disconnect();
  caps_ = 0;
  connect_pending_ = false;
  memory_ = bp32::LinkMemory{};
  leds_sent_ = -1;
  g_probe_subtype.store(-1);
  g_report.store(-1);
}

InputSample Bluepad32RemoteLink::poll(uint32_t now_ms) {
  BP32.update();  // fetches the latest data; fires onConnected / onDisconnected

  if (ctl_ != nullptr && !ctl_->isConnected()) drop(now_ms);
  // The class, once this connection's first report is in: a Balance Board,
  // or anything not reporting as a gamepad, goes.
  if (ctl_ != nullptr && !admission_.keep(ctl_->hasData(), static_cast<int>(ctl_->getClass()))) {
    ctl_->disconnect();
    drop(now_ms);
  }
  if (ctl_ != nullptr && !gamepad_ && g_probe_done.load()) {
    const int sub = g_probe_subtype.load();
    if (sub >= 0 && !isWiiRemoteSubtype(sub)) {
      ctl_->disconnect();  // a Wii U Pro, Classic Controller, Balance Board...: not a remote
      drop(now_ms);
    }
  }

  bp32::GamepadSnapshot g;
  if (ctl_ != nullptr) {
    g.connected = true;
    g.has_data = ctl_->hasData();
    g.dpad = ctl_->dpad();
    g.buttons = ctl_->buttons();
    g.misc = ctl_->miscButtons();
    g.accel[0] = ctl_->accelX();
    g.accel[1] = ctl_->accelY();
    g.accel[2] = ctl_->accelZ();
    g.axis_x = ctl_->axisX();
    g.axis_y = ctl_->axisY();
    g.axis_rx = ctl_->axisRX();
    g.axis_ry = ctl_->axisRY();
    g.brake = ctl_->brake();
    g.throttle = ctl_->throttle();
    g.model = ctl_->getModel();
  }
  InputSample s;
  if (gamepad_) {
    s = bp32::makeGamepadSample(g, memory_, now_ms);
  } else {
    // The layout of this very data: a report the filter decoded says so in
    // `brake` (0x32 layout); else the report mode in use (until the probe
    // has run: the subtype Bluepad32 chose, i.e. what it requested).
    const int sub = g_probe_subtype.load();
    const int report = g_report.load();
    const uint8_t in_use = report >= 0 ? static_cast<uint8_t>(report) : bp32::reportInUse(sub, false);
    const bp32::WiiLayout layout =
        g.brake == esp32::kDecodedMarker ? bp32::WiiLayout::kNunchuk : bp32::layoutOf(in_use, sub);
    if (g.brake == esp32::kDecodedMarker) g.brake = 0;
    s = bp32::makeRemoteSample(g, memory_, now_ms, layout);

    // Silent remote: request its report mode again (at most once a second).
    if (ctl_ != nullptr && g_probe_done.load() &&
        bp32::reprobeDue(now_ms, memory_, connected_ms_, last_probe_ms_)) {
      last_probe_ms_ = now_ms;
      startProbe(ctl_->index());
    }
  }

  if (ctl_ != nullptr && connect_pending_ &&
      (g_probe_done.load() || timeReached(now_ms, connected_ms_ + kProbeWaitMs)))
    connect_pending_ = false;
  setLeds(leds_wanted_);  // (re)sends after a connection, once the mode is settled
  return s;
}

void Bluepad32RemoteLink::setLeds(uint8_t mask) {
  leds_wanted_ = static_cast<uint8_t>(mask & 0x0F);
  if (ctl_ == nullptr || connect_pending_ || !ctl_->isConnected()) return;
  if (leds_sent_ == leds_wanted_) return;
  // Queued; sent with the next report. A Wii Remote always has them.
  if (!gamepad_ || (caps_ & ARDUINO_PROPERTY_FLAG_PLAYER_LEDS)) {
    ctl_->setPlayerLEDs(leds_wanted_);
  } else if (caps_ & ARDUINO_PROPERTY_FLAG_PLAYER_LIGHTBAR) {
    const bp32::Rgb c = bp32::lightbarColour(leds_wanted_);
    ctl_->setColorLED(c.r, c.g, c.b);
  }
  leds_sent_ = leds_wanted_;
}

void Bluepad32RemoteLink::rumble(uint16_t duration_ms) {
  if (ctl_ == nullptr || !ctl_->isConnected()) return;
  if (gamepad_ && !(caps_ & ARDUINO_PROPERTY_FLAG_RUMBLE)) return;  // no motor
  const uint32_t now = clock_.millis();
  if (duration_ms != 0 && !timeReached(now, rumble_until_ms_)) return;  // a pulse is running
  // The Wii Remote's motor is on/off: Bluepad32 ignores both magnitudes; a
  // gamepad gets a firm pulse on both motors.
  ctl_->playDualRumble(0 /*delayedStartMs*/, duration_ms, gamepad_ ? 0xA0 : 0xFF, gamepad_ ? 0xA0 : 0xFF);
  rumble_until_ms_ = now + duration_ms;
}

void Bluepad32RemoteLink::allowNewConnections(bool allow) {
  if (scan_known_ && allow == scanning_) return;
  // false: stop scanning; remotes paired before can still connect by themselves.
  BP32.enableNewBluetoothConnections(allow);
  scan_known_ = true;
  scanning_ = allow;
}

}  // namespace esp32
}  // namespace wiiarm
