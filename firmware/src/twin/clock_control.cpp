#include "clock_control.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace wiiarm::twin {

ClockControl::ClockControl() { fcntl(0, F_SETFL, fcntl(0, F_GETFL) | O_NONBLOCK); }

ClockControl::Request ClockControl::poll() {
  Request r;
  char chunk[256];
  while (!closed_) {
    const ssize_t n = ::read(0, chunk, sizeof chunk);
    if (n > 0) {
      buf_.append(chunk, size_t(n));
      continue;
    }
    if (n == 0) closed_ = true;
    break;  // EAGAIN or EOF
  }
  const size_t nl = buf_.find('\n');
  if (nl == std::string::npos) {
    if (closed_) r.kind = Kind::kClosed;
    return r;
  }
  std::istringstream line(buf_.substr(0, nl));
  buf_.erase(0, nl + 1);
  std::string verb, arg, extra;
  line >> verb >> arg >> extra;
  if (verb == "now" && arg.empty()) {
    r.kind = Kind::kNow;
  } else if (verb == "advance" && !arg.empty() && extra.empty()) {
    char* end = nullptr;
    const double ms = std::strtod(arg.c_str(), &end);
    if (*end != '\0' || !std::isfinite(ms) || ms < 0 || ms > 86400e3) {
      r.kind = Kind::kBad;
      r.error = "advance needs milliseconds, 0..86400000";
    } else {
      r.kind = Kind::kAdvance;
      r.us = static_cast<uint64_t>(std::llround(ms * 1000.0));
    }
  } else {
    r.kind = Kind::kBad;
    r.error = "unknown request (advance MS | now)";
  }
  return r;
}

void ClockControl::reply(const std::string& line) {
  std::fputs((line + "\n").c_str(), stdout);
  std::fflush(stdout);
}

}  // namespace wiiarm::twin
