#include "replay_remote.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace wiiarm::twin {

namespace {
bool toLong(const std::string& s, long& v) {
  char* end = nullptr;
  v = std::strtol(s.c_str(), &end, 10);
  return end != s.c_str() && *end == '\0';
}
bool toFloat(const std::string& s, float& v) {
  char* end = nullptr;
  v = std::strtof(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(v);
}
}  // namespace

bool parseReplay(const std::string& path, ReplayInput& out, std::string& err) {
  struct stat st {};
  if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return err = path + ": is a directory", false;
  std::ifstream f(path);
  if (!f) return err = path + ": cannot open", false;
  std::string line;
  int no = 0;
  std::vector<std::string> pending;
  bool pending_sync = false;
  ReplayPose pending_pose;
  auto fail = [&](const std::string& why) { return err = path + ":" + std::to_string(no) + ": " + why, false; };
  while (std::getline(f, line)) {
    ++no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string verb;
    ss >> verb;
    if (verb == "console") {
      std::string rest;
      std::getline(ss, rest);
      pending.push_back(rest.substr(rest.find_first_not_of(' ') == std::string::npos ? 0 : rest.find_first_not_of(' ')));
      continue;
    }
    std::vector<std::string> w;
    for (std::string a; ss >> a;) w.push_back(a);
    if (verb == "init" || verb == "sync") {
      if (w.size() < 3 || w.size() > 2 + kMaxJoints) return fail(verb + " MODE GRIPPER Q0..Qn-1");
      ReplayPose pose;
      long mode;
      if (!toLong(w[0], mode) || mode < 0 || mode > 2 || !toFloat(w[1], pose.gripper))
        return fail("bad " + verb);
      pose.mode = int(mode);
      pose.joints = int(w.size()) - 2;
      for (int i = 0; i < pose.joints; ++i)
        if (!toFloat(w[2 + i], pose.q[i])) return fail("bad joint value '" + w[2 + i] + "'");
      if (verb == "init") {
        out.init = pose;
        out.has_init = true;
      } else {
        pending_pose = pose;
        pending_sync = true;
      }
    } else if (verb == "tick") {
      if (w.size() != 8) return fail("tick T CONNECTED FRESH ACCEL_VALID BUTTONS AX AY AZ");
      long v[8];
      for (int i = 0; i < 8; ++i)
        if (!toLong(w[i], v[i])) return fail("not an integer: '" + w[i] + "'");
      ReplayTick t;
      t.t_ms = static_cast<uint32_t>(v[0]);
      if (!out.ticks.empty() && t.t_ms < out.ticks.back().t_ms) return fail("time goes backwards");
      t.sample.connected = v[1] != 0;
      // Recordings before input devices existed: a connected remote is a Wii Remote.
      t.sample.device = t.sample.connected ? InputDevice::kWiiRemote : InputDevice::kNone;
      t.sample.fresh = v[2] != 0;
      t.sample.accel_valid = v[3] != 0;
      t.sample.buttons = static_cast<uint16_t>(v[4]);
      for (int i = 0; i < 3; ++i) t.sample.accel[i] = static_cast<int16_t>(v[5 + i]);
      t.console_before.swap(pending);
      t.sync = pending_sync;
      t.pose = pending_pose;
      pending_sync = false;
      out.ticks.push_back(std::move(t));
    } else {
      return fail("unknown line '" + verb + "'");
    }
  }
  out.console_after.swap(pending);
  if (out.ticks.empty()) return err = path + ": no ticks", false;
  return true;
}

InputSample ReplayRemote::poll(uint32_t now_ms) {
  InputSample s = in_.ticks[index_].sample;
  // The recording has the "a report arrived" bit per tick; the time of the
  // latest report follows from it (what the input timeout looks at).
  if (s.fresh || !have_report_) {
    last_report_ms_ = now_ms;
    have_report_ = true;
  }
  s.last_report_ms = last_report_ms_;
  return s;
}

}  // namespace wiiarm::twin
