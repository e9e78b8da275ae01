#include "scripted_remote.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdarg>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace wiiarm::twin {

namespace {

constexpr float kPi = 3.14159265358979f;
constexpr uint32_t kReportPeriodMs = 10;  // the Wii Remote's ~100 Hz
constexpr uint32_t kTapMs = 100;

struct ButtonName {
  const char* name;
  uint16_t bit;
};
constexpr ButtonName kButtons[] = {
    {"UP", kBtnUp}, {"DOWN", kBtnDown}, {"LEFT", kBtnLeft}, {"RIGHT", kBtnRight},
    {"A", kBtnA}, {"B", kBtnB}, {"1", kBtnOne}, {"2", kBtnTwo}, {"ONE", kBtnOne},
    {"TWO", kBtnTwo}, {"PLUS", kBtnPlus}, {"+", kBtnPlus}, {"MINUS", kBtnMinus},
    {"-", kBtnMinus}, {"HOME", kBtnHome}};

bool buttonBit(const std::string& name, uint16_t& bit) {
  std::string up;
  for (char c : name) up += char(std::toupper(static_cast<unsigned char>(c)));
  for (const auto& b : kButtons)
    if (up == b.name) return bit = b.bit, true;
  return false;
}

bool toFloat(const std::string& s, float& v) {
  char* end = nullptr;
  v = std::strtof(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(v);
}

// What each verb accepts; checked at parse time so a typo fails before the run.
bool checkArgs(const ScriptEvent& e, std::string& why) {
  const auto n = e.args.size();
  float f;
  uint16_t bit;
  if (e.verb == "connect") {
    // connect [NAME] [accel|buttons]: the name first; a second word must be
    // the mode (so `connect operator acel` is a typo, not a remote "acel").
    const bool mode_last = n == 0 || e.args[n - 1] == "accel" || e.args[n - 1] == "buttons";
    const bool name_ok = n < 2 || (e.args[0] != "accel" && e.args[0] != "buttons");
    if (n <= 2 && (n < 2 || mode_last) && name_ok) return true;
    if (n == 2 && !mode_last)
      return why = "connect: '" + e.args[1] + "' is not accel or buttons (connect [NAME] [accel|buttons])", false;
    return why = "connect [NAME] [accel|buttons]", false;
  }
  if (e.verb == "paired") return n == 1 || (why = "paired NAME", false);
  if (e.verb == "disconnect" || e.verb == "silence" || e.verb == "resume" || e.verb == "end")
    return n == 0 || (why = e.verb + " takes no arguments", false);
  if (e.verb == "press" || e.verb == "release" || e.verb == "tap") {
    if (n == 0) return why = e.verb + " needs button names", false;
    for (const auto& a : e.args)
      if (!buttonBit(a, bit)) return why = "unknown button '" + a + "' (UP DOWN LEFT RIGHT A B 1 2 PLUS MINUS HOME)", false;
    return true;
  }
  if (e.verb == "tilt") {
    const bool ok = (n == 2 || (n == 4 && e.args[2] == "over")) && toFloat(e.args[0], f) &&
                    toFloat(e.args[1], f) && (n == 2 || (toFloat(e.args[3], f) && f >= 0));
    return ok || (why = "tilt PITCH ROLL [over SECONDS] (degrees)", false);
  }
  if (e.verb == "accel") {
    bool ok = n == 3;
    for (size_t i = 0; ok && i < 3; ++i) ok = toFloat(e.args[i], f) && f >= -512.f && f <= 511.f;
    return ok || (why = "accel X Y Z (raw counts, -512..511)", false);
  }
  if (e.verb == "noise" || e.verb == "gravity")
    return (n == 1 && toFloat(e.args[0], f) && f >= 0) || (why = e.verb + " VALUE (counts)", false);
  if (e.verb == "console") return n > 0 || (why = "console LINE", false);
  why = "unknown command '" + e.verb + "'";
  return false;
}

}  // namespace

bool parseScript(const std::string& path, std::vector<ScriptEvent>& out, std::string& err) {
  struct stat st {};
  if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    return err = path + ": is a directory, not a script", false;
  std::ifstream in(path);
  if (!in) return err = path + ": cannot open (" + std::strerror(errno) + ")", false;
  std::string line;
  int no = 0;
  uint32_t last_t = 0;
  while (std::getline(in, line)) {
    ++no;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ss(line);
    std::string t_str;
    if (!(ss >> t_str)) continue;
    float t;
    if (!toFloat(t_str, t) || t < 0 || t > 86400)
      return err = path + ":" + std::to_string(no) + ": time '" + t_str + "' is not seconds (0..86400)", false;
    ScriptEvent e;
    e.t_ms = static_cast<uint32_t>(std::lround(t * 1000.f));
    e.line = no;
    if (!(ss >> e.verb)) return err = path + ":" + std::to_string(no) + ": missing command", false;
    if (e.verb == "console") {
      std::string rest;
      std::getline(ss, rest);
      const auto start = rest.find_first_not_of(" \t");
      if (start != std::string::npos) e.args.push_back(rest.substr(start));
    } else {
      std::string a;
      while (ss >> a) e.args.push_back(a);
    }
    if (e.t_ms < last_t)
      return err = path + ":" + std::to_string(no) + ": time goes backwards", false;
    std::string why;
    if (!checkArgs(e, why)) return err = path + ":" + std::to_string(no) + ": " + why, false;
    last_t = e.t_ms;
    out.push_back(e);
  }
  if (out.empty()) return err = path + ": no events", false;
  return true;
}

void accelForTilt(float pitch_deg, float roll_deg, float g, int16_t out[3]) {
  // Gravity in the remote's frame for pitch about its lateral (x) axis and
  // roll about its long (y) axis; flat and still reads (0, 0, +g).
  const float p = pitch_deg * kPi / 180.f, r = roll_deg * kPi / 180.f;
  const float v[3] = {-g * std::sin(r) * std::cos(p), -g * std::sin(p), g * std::cos(r) * std::cos(p)};
  for (int i = 0; i < 3; ++i) out[i] = static_cast<int16_t>(std::lround(std::fmax(-512.f, std::fmin(511.f, v[i]))));
}

ScriptedRemote::ScriptedRemote(std::vector<ScriptEvent> events, const std::string& log_path)
    : events_(std::move(events)) {
  if (!log_path.empty()) log_ = std::fopen(log_path.c_str(), "w");
  end_ms_ = events_.empty() ? 0 : events_.back().t_ms;
  for (const auto& e : events_)
    if (e.verb == "end") end_ms_ = e.t_ms;
}

ScriptedRemote::ScriptedRemote(std::vector<ScriptEvent> events, std::FILE* log)
    : ScriptedRemote(std::move(events), std::string()) {
  log_ = log;
  owns_log_ = false;
}

ScriptedRemote::~ScriptedRemote() {
  if (log_ && owns_log_) std::fclose(log_);
}

void ScriptedRemote::log(uint32_t t, const char* fmt, ...) {
  if (!log_) return;
  std::fprintf(log_, "%u ", unsigned(t));
  va_list ap;
  va_start(ap, fmt);
  std::vfprintf(log_, fmt, ap);
  va_end(ap);
  std::fputc('\n', log_);
  std::fflush(log_);
}

void ScriptedRemote::apply(const ScriptEvent& e, uint32_t now) {
  uint16_t bit = 0;
  if (e.verb == "paired") {
    paired_.insert(e.args[0]);
  } else if (e.verb == "connect") {
    std::string name = "operator";
    accel_mode_ = true;
    for (const auto& a : e.args) {
      if (a == "buttons") accel_mode_ = false;
      else if (a != "accel") name = a;
    }
    if (!allow_new_ && !paired_.count(name)) {
      log(now, "refused %s", name.c_str());
      return;
    }
    paired_.insert(name);
    connected_ = true;
    silent_ = false;
    last_report_ms_ = now;
    log(now, "connected %s %s", name.c_str(), accel_mode_ ? "accel" : "buttons");
  } else if (e.verb == "disconnect") {
    connected_ = false;
    buttons_ = 0;
    log(now, "disconnected");
  } else if (e.verb == "silence") {
    silent_ = true;
  } else if (e.verb == "resume") {
    silent_ = false;
  } else if (e.verb == "press" || e.verb == "tap") {
    for (const auto& a : e.args) {
      buttonBit(a, bit);
      buttons_ |= bit;
      if (e.verb == "tap") taps_.push_back({bit, now + kTapMs});
    }
  } else if (e.verb == "release") {
    for (const auto& a : e.args) {
      buttonBit(a, bit);
      buttons_ &= static_cast<uint16_t>(~bit);
    }
  } else if (e.verb == "tilt") {
    float p, r, over = 0;
    toFloat(e.args[0], p);
    toFloat(e.args[1], r);
    if (e.args.size() == 4) toFloat(e.args[3], over);
    // Start the ramp from wherever the current ramp is now.
    const float k = ramp_end_ > ramp_start_ && now < ramp_end_
                        ? float(now - ramp_start_) / float(ramp_end_ - ramp_start_) : 1.f;
    pitch0_ = pitch0_ + (pitch1_ - pitch0_) * k;
    roll0_ = roll0_ + (roll1_ - roll0_) * k;
    pitch1_ = p;
    roll1_ = r;
    ramp_start_ = now;
    ramp_end_ = now + static_cast<uint32_t>(std::lround(over * 1000.f));
    raw_accel_ = false;
  } else if (e.verb == "accel") {
    float v;
    for (int i = 0; i < 3; ++i) {
      toFloat(e.args[i], v);
      raw_[i] = static_cast<int16_t>(std::lround(v));
    }
    raw_accel_ = true;
  } else if (e.verb == "noise") {
    toFloat(e.args[0], noise_);
  } else if (e.verb == "gravity") {
    toFloat(e.args[0], g_counts_);
  } else if (e.verb == "console") {
    console_lines_.push_back(e.args[0]);
  }
}

uint16_t ScriptedRemote::currentButtons(uint32_t now) {
  for (auto it = taps_.begin(); it != taps_.end();) {
    if (now >= it->second) {
      buttons_ &= static_cast<uint16_t>(~it->first);
      it = taps_.erase(it);
    } else {
      ++it;
    }
  }
  return buttons_;
}

InputSample ScriptedRemote::poll(uint32_t now) {
  while (next_ < events_.size() && events_[next_].t_ms <= now) apply(events_[next_++], now);
  now_ = now;
  InputSample s;
  s.connected = connected_;
  s.device = connected_ ? InputDevice::kWiiRemote : InputDevice::kNone;
  if (!connected_) {
    have_polled_ = false;
    last_sent_ = s;
    return s;
  }
  s.buttons = currentButtons(now);
  s.accel_valid = accel_mode_;
  if (accel_mode_) {
    if (raw_accel_) {
      for (int i = 0; i < 3; ++i) s.accel[i] = raw_[i];
    } else {
      const float k = ramp_end_ > ramp_start_ && now < ramp_end_
                          ? float(now - ramp_start_) / float(ramp_end_ - ramp_start_) : 1.f;
      accelForTilt(pitch0_ + (pitch1_ - pitch0_) * k, roll0_ + (roll1_ - roll0_) * k, g_counts_, s.accel);
    }
    if (noise_ > 0) {
      for (auto& a : s.accel) {
        // xorshift32 + a crude triangular distribution: deterministic noise.
        rng_ ^= rng_ << 13; rng_ ^= rng_ >> 17; rng_ ^= rng_ << 5;
        const float u1 = float(rng_ & 0xffff) / 65535.f;
        rng_ ^= rng_ << 13; rng_ ^= rng_ >> 17; rng_ ^= rng_ << 5;
        const float u2 = float(rng_ & 0xffff) / 65535.f;
        a = static_cast<int16_t>(a + std::lround((u1 + u2 - 1.f) * noise_ * 2.45f));
      }
    }
  }
  // Reports: every 10 ms in accel mode, on change in button mode; none while silent.
  bool report = false;
  if (!silent_) {
    // The remote's own 100 Hz schedule, not "10 ms since the last report":
    // a control tick that runs a millisecond early must not skip a report.
    const bool due = !have_polled_ || now >= next_report_ms_;
    const bool changed = s.buttons != last_sent_.buttons;
    report = accel_mode_ ? (due || changed) : (!have_polled_ || changed);
  }
  if (report) {
    last_report_ms_ = now;
    next_report_ms_ = now - (now % kReportPeriodMs) + kReportPeriodMs;
  }
  s.fresh = report;
  s.last_report_ms = last_report_ms_;
  if (silent_ || !report) {
    // Between reports the host only has the last report's content.
    s.buttons = last_sent_.buttons;
    for (int i = 0; i < 3; ++i) s.accel[i] = last_sent_.accel[i];
  }
  have_polled_ = true;
  if (report) last_sent_ = s;
  return s;
}

void ScriptedRemote::setLeds(uint8_t mask) { log(now_, "leds %u", unsigned(mask)); }

void ScriptedRemote::rumble(uint16_t duration_ms) { log(now_, "rumble %u", unsigned(duration_ms)); }

void ScriptedRemote::allowNewConnections(bool allow) {
  if (allow != allow_new_) log(now_, "allow_new %d", allow ? 1 : 0);
  allow_new_ = allow;
}

std::vector<std::string> ScriptedRemote::takeConsoleLines() {
  std::vector<std::string> out;
  out.swap(console_lines_);
  return out;
}

bool ScriptedRemote::finished(uint32_t now_ms) const { return next_ >= events_.size() && now_ms >= end_ms_; }

bool ScriptedRemote::pendingUpTo(uint32_t t_ms) const { return next_ < events_.size() && events_[next_].t_ms <= t_ms; }

}  // namespace wiiarm::twin
