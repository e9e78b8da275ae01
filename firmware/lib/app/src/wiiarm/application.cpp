#include "wiiarm/application.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "wiiarm/arm_registry.h"

namespace wiiarm {

namespace {

const ArmDescriptor& fallbackArm(const AppInfo& info) {
  const ArmDescriptor* arm = findArm(info.default_arm);
  return arm ? *arm : armAt(0);
}

ConsoleConfig consoleConfig(const AppInfo& info) {
  ConsoleConfig c;
  c.firmware_version = info.firmware_version;
  c.baud = info.console_baud;
  c.find_arm = &findArm;
  c.arm_count = &armCount;
  c.arm_at = &armAt;
  return c;
}

// The arm file's servo wiring with the calibration the user tuned on top.
ServoMap servoMapFor(const ArmDescriptor& arm, const Settings& s) {
  ServoMap map = servoMapOf(arm);
  for (int i = 0; i < arm.joints; ++i) {
    const JointSettings& j = s.joint[i];
    ServoCalibration& c = map.joint[i];
    c.q_a = j.q_a;
    c.q_b = j.q_b;
    c.raw_a = j.raw_a;
    c.raw_b = j.raw_b;
    c.us_a = j.us_a;
    c.us_b = j.us_b;
  }
  if (map.gripper.present) {
    map.gripper.raw_open = s.gripper.raw_open;
    map.gripper.raw_closed = s.gripper.raw_closed;
    map.gripper.us_open = s.gripper.us_open;
    map.gripper.us_closed = s.gripper.us_closed;
  }
  return map;
}

JointArray homePose(const ArmDescriptor& arm) {
  JointArray q{};
  for (int i = 0; i < arm.joints; ++i) q[i] = arm.joint[i].home;
  return q;
}

}  // namespace

Application::Application(const AppPorts& ports, const AppInfo& info)
    : ports_(ports), info_(info),
      console_(ports.console, ports.store, *this, consoleConfig(info), fallbackArm(info)),
      servo_(ports.servo_serial, ports.servo_pwm) {}

void Application::begin(bool pair_requested) {
  const uint32_t now = ports_.clock.millis();
  console_.begin(now);
  // Servos have no position feedback: at power-up the best known pose is
  // the home pose, which the arm file chooses well inside the limits.
  buildArm(nullptr);
  pairing_.begin(console_.settings().paired, pair_requested, now);
  allow_new_ = pairing_.allowNewConnections(now);
  ports_.remote.allowNewConnections(allow_new_);
  allow_new_sent_ = true;
  if (pair_requested) console_.emitEvent(now, "pairing", "\"open\":true");
  next_tick_us_ = ports_.clock.micros();
  started_ = true;
}

void Application::buildArm(const JointArray* pose) {
  const ArmDescriptor& arm = console_.arm();
  teleop_.reset();  // it refers to the solver: destroy it first
  solver_.emplace(arm);
  teleop_.emplace(arm, solver_->engine());
  applySettings();
  teleop_->resetPose(pose ? *pose : homePose(arm));
}

void Application::applySettings() {
  const Settings& s = console_.settings();
  const ArmDescriptor& arm = console_.arm();
  const TeleopConfig cfg = sanitized(s.teleop);
  // Scheduled in microseconds: 300 Hz runs at 300.03 Hz, not at 333 (a 3 ms
  // period), so the target moves at speed.linear, not 11 % faster.
  period_us_ = controlPeriodUs(cfg.control_hz);
  const float dt = 1.f / float(cfg.control_hz);
  teleop_->configure(cfg, toIkParams(s, arm, dt));

  if (ports_.servo_serial && s.servo_baud != serial_baud_) {
    ports_.servo_serial->setBaud(s.servo_baud);
    serial_baud_ = s.servo_baud;
  }
  ServoOutputConfig out;
  out.kind = s.output;
  out.baud = s.servo_baud;
  out.period_us = period_us_;
  out.pwm_outputs = ports_.pwm_outputs;
  // No servo command moves faster than its joint may (gripper: speed.gripper),
  // whatever asks for more: a calibration change, a load, another arm.
  for (int i = 0; i < arm.joints && i < kMaxJoints; ++i) out.max_speed[i] = s.joint[i].max_speed;
  out.gripper_speed = cfg.gripper_speed;
  const ServoMap map = servoMapFor(arm, s);
  // Reconfigured only when something the outputs use changed: a `set` of a
  // tuning value every tick must not disturb the send schedule.
  if (servo_configured_ && map == servo_map_ && out == servo_cfg_) return;
  servo_map_ = map;
  servo_cfg_ = out;
  servo_configured_ = true;
  const ConfigError err = servo_.configure(map, out);
  servo_warning_ = nullptr;
  if (err != ConfigError::kNone) {
    // The outputs stay silent rather than drive a servo on a wrong channel.
    servo_warning_ = "servo output disabled: check out.kind and the channels";
    char fields[96];
    std::snprintf(fields, sizeof fields, "\"error\":\"%s\"", configErrorName(err));
    console_.emitEvent(ports_.clock.millis(), "servo_config", fields);
  }
}

void Application::poll() {
  if (!started_) return;
  const uint32_t now = ports_.clock.millis();
  console_.poll(now);
  const uint32_t now_us = ports_.clock.micros();
  if (static_cast<int32_t>(now_us - next_tick_us_) < 0) return;
  controlTick(now);
  next_tick_us_ += period_us_;
  if (static_cast<int32_t>(now_us - next_tick_us_) >= static_cast<int32_t>(period_us_)) {
    // More than a period behind (a long flash write, a debugger): skip the
    // missed ticks instead of running them back to back.
    ++stats_.late_ticks;
    next_tick_us_ = now_us + period_us_;
  }
}

void Application::serviceConsole() {
  if (started_) console_.poll(ports_.clock.millis());
}

uint32_t Application::usUntilNextTick() {
  const int32_t d = static_cast<int32_t>(next_tick_us_ - ports_.clock.micros());
  return d > 0 ? static_cast<uint32_t>(d) : 0u;
}

void Application::restorePose(const JointArray& q, Mode mode, float gripper, bool keep_solver_history) {
  teleop_->resetPose(q, keep_solver_history);
  teleop_->setMode(mode);
  teleop_->setGripper(gripper);
}

void Application::controlTick(uint32_t now) {
  const InputSample sample = ports_.remote.poll(now);
  updatePairing(sample, now);
  const TeleopOutput& out = teleop_->tick(sample, now);
  if (sample.connected) {
    if (out.leds != leds_sent_) {
      ports_.remote.setLeds(out.leds);
      leds_sent_ = out.leds;
    }
    if (out.rumble_ms > 0) ports_.remote.rumble(out.rumble_ms);
  } else {
    leds_sent_ = -1;  // resend on the next connection
  }
  // An emergency hold freezes the servos too: a calibration changed meanwhile
  // ramps in after the release.
  servo_.update(out.q, out.gripper, teleop_->held());
  const uint16_t flags = flagsOf(out);
  announceChanges(out, flags, now);
  sendTelemetry(sample, out, flags, now);
  ++stats_.ticks;
}

uint16_t Application::flagsOf(const TeleopOutput& out) const {
  return static_cast<uint16_t>(out.flags | (servo_.status().ramping_mask ? kFlagRamping : 0));
}

// Mode, hold and ramp changes (from the remote or the console) as events, so
// a log shows why the arm stopped or started to move differently.
void Application::announceChanges(const TeleopOutput& out, uint16_t flags, uint32_t now) {
  const int mode = static_cast<int>(out.mode);
  if (mode != mode_sent_) {
    char fields[40];
    std::snprintf(fields, sizeof fields, "\"mode\":\"%s\"", modeName(out.mode));
    if (mode_sent_ >= 0) console_.emitEvent(now, "mode", fields);
    mode_sent_ = mode;
  }
  const int held = teleop_->held() ? 1 : 0;
  if (held != hold_sent_) {
    if (hold_sent_ >= 0) console_.emitEvent(now, "hold", held ? "\"on\":true" : "\"on\":false");
    hold_sent_ = held;
  }
  // Narrowed limits or a new calibration being ramped into (no jump).
  const int ramping = (flags & kFlagRamping) ? 1 : 0;
  if (ramping != ramp_sent_) {
    if (ramp_sent_ >= 0 || ramping) console_.emitEvent(now, "ramp", ramping ? "\"on\":true" : "\"on\":false");
    ramp_sent_ = ramping;
  }
}

void Application::updatePairing(const InputSample& s, uint32_t now) {
  char fields[48];
  if (s.connected && !was_connected_) {
    if (pairing_.onRemoteConnected(now)) console_.setPaired(true, now);
    std::snprintf(fields, sizeof fields, "\"connected\":true,\"device\":\"%s\"", inputDeviceName(s.device));
    console_.emitEvent(now, "remote", fields);
  } else if (!s.connected && was_connected_) {
    console_.emitEvent(now, "remote", "\"connected\":false");
  } else if (s.connected && s.device != device_sent_) {
    // A Nunchuk plugged in or out under a live connection.
    std::snprintf(fields, sizeof fields, "\"device\":\"%s\"", inputDeviceName(s.device));
    console_.emitEvent(now, "device", fields);
  }
  was_connected_ = s.connected;
  device_sent_ = s.connected ? s.device : InputDevice::kNone;
  const bool allow = pairing_.allowNewConnections(now);
  if (allow != allow_new_ || !allow_new_sent_) {
    ports_.remote.allowNewConnections(allow);
    allow_new_ = allow;
    allow_new_sent_ = true;
  }
}

void Application::sendTelemetry(const InputSample& s, const TeleopOutput& out, uint16_t flags, uint32_t now) {
  TelemetryRecord r;
  r.tick = stats_.ticks;
  r.t_ms = now;
  r.mode = static_cast<uint8_t>(out.mode);
  r.connected = s.connected;
  r.fresh = s.fresh;
  r.accel_valid = s.accel_valid;
  r.limit_mask = out.limit_mask;
  r.flags = flags;
  r.buttons = static_cast<uint16_t>(s.buttons & kInputButtonMask);
  for (int i = 0; i < 3; ++i) {
    r.accel[i] = s.accel[i];
    r.target[i] = out.target[i];
    r.ee[i] = out.ee[i];
  }
  r.joints = console_.arm().joints;
  for (int i = 0; i < r.joints; ++i) r.q[i] = out.q[i];
  r.gripper = out.gripper;
  r.lambda = out.ik.lambda_used;
  // Events raised this tick (connect, ...) go out first; a record is only
  // dropped when the link really has no room, not because an event waits.
  console_.flush();
  console_.telemetry(r);
}

void Application::onParamChanged(const char*) { applySettings(); }

void Application::onSettingsReplaced(bool arm_changed) {
  if (arm_changed) {
    buildArm(nullptr);
  } else {
    applySettings();
  }
}

void Application::fillStatus(ConsoleStatus& st) {
  const TeleopOutput& out = teleop_->output();
  const uint32_t now = ports_.clock.millis();
  st.mode = out.mode;
  st.hold = teleop_->held();
  st.connected = was_connected_;
  st.pairing = pairing_.windowOpen(now);
  for (int i = 0; i < kMaxJoints; ++i) st.q[i] = out.q[i];
  for (int i = 0; i < 3; ++i) {
    st.target[i] = out.target[i];
    st.ee[i] = out.ee[i];
  }
  st.gripper = out.gripper;
  st.flags = flagsOf(out);
  st.late_ticks = stats_.late_ticks;
  // The console adds its own (settings) warning; these are the app's.
  st.warning_count = 0;
  if (info_.platform_warning) st.warnings[st.warning_count++] = info_.platform_warning;
  if (servo_warning_ && st.warning_count < kStatusMaxWarnings) st.warnings[st.warning_count++] = servo_warning_;
  if (servo_.status().refused_total > 0 && st.warning_count < kStatusMaxWarnings)
    st.warnings[st.warning_count++] = "servo positions were refused (outside the raw range)";
}

bool Application::setMode(Mode mode) {
  teleop_->setMode(mode);
  return true;
}

bool Application::setHold(bool on) {
  teleop_->setHold(on);
  return true;
}

bool Application::goHome() { return teleop_->goHome(); }

bool Application::openPairing() {
  pairing_.openWindow(ports_.clock.millis());
  return true;
}

}  // namespace wiiarm
