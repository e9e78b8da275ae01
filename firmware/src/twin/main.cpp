// The native twin: the firmware's application loop (firmware/lib/app) on the
// host, with a scripted Wii Remote, the console on a pty or a file, settings
// in a file and servo output captured. See docs/twin.md.
//
//   program --arm lynx6 --script session.wiis [options]
//     --realtime           run on the wall clock (default: as fast as possible)
//     --pty [LINK]         console on a pseudo-terminal (implies --realtime);
//                          prints "console: /dev/pts/N"; LINK: stable symlink
//     --console-out FILE   console output in fast mode (default: stdout)
//     --settings FILE      persistent settings (default: none, nothing is saved)
//     --ssc-out FILE       serial servo bytes (FILE) and their index (FILE.idx)
//     --pwm-out FILE       PWM pulse widths, "t_ms output us" lines
//     --remote-log FILE    what the firmware did to the remote (LEDs, rumble, pairing)
//     --pair               the pairing button is held at boot
//     --console-baud N     limit the console to N baud (8N1, 10 bits a byte),
//                          as a UART would; default: no limit
//     --duration SECONDS   stop after this time (default: the script's end;
//                          with --pty: run until killed)
//     --boot-noise         console output mixed with an ESP32's boot and log
//                          lines, as on UART0 (esp32_console_noise.h)
//     --platform-warning TEXT  a target start-up warning for status (as the
//                          ESP32 reports NVS erased at boot)
//
//   program --arm lynx6 --replay INPUT --console-out FILE [--ssc-out F]
//     runs recorded per-tick inputs (replay_remote.h) as fast as possible
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <memory>
#include <string>

#include "console_ports.h"
#include "esp32_console_noise.h"
#include "file_store.h"
#include "replay_remote.h"
#include "scripted_remote.h"
#include "servo_capture.h"
#include "twin_clock.h"
#include "wiiarm/application.h"
#include "wiiarm/arm_registry.h"

using namespace wiiarm;
using namespace wiiarm::twin;

namespace {

volatile sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

struct Options {
  std::string arm = "lynx6";
  std::string script, replay, console_out, settings, ssc_out, pwm_out, remote_log, pty_link;
  std::string platform_warning;
  bool realtime = false, pty = false, pair = false, boot_noise = false;
  float duration = -1.f;
  long console_baud = 0;
};

int usage(const char* msg) {
  std::fprintf(stderr, "twin: %s\nusage: program --arm NAME --script FILE [--realtime] [--pty [LINK]] "
               "[--console-out F] [--settings F] [--ssc-out F] [--pwm-out F] [--remote-log F] [--pair] "
               "[--duration S]\n", msg);
  return 2;
}

// A UART's worth of bandwidth on top of any port: bytes per millisecond
// accumulate like a transmit FIFO drains (token bucket, one byte = 10 bits),
// so telemetry meets the same budget as on a device.
class BaudLimitedPort final : public TextPort {
 public:
  BaudLimitedPort(TextPort& inner, Clock& clock, long baud) : inner_(inner), clock_(clock), baud_(baud) {}
  int read() override { return inner_.read(); }
  void write(const char* d, size_t n) override {
    refill();
    credit_ -= double(n);
    inner_.write(d, n);
  }
  size_t writable() override {
    refill();
    const double room = kFifo + credit_;
    return room > 0 ? size_t(room) : 0;
  }

 private:
  static constexpr double kFifo = 128;  // the ESP32 UART's hardware FIFO
  void refill() {
    const uint32_t now = clock_.millis();
    credit_ += double(now - last_) * double(baud_) / 10000.0;
    if (credit_ > 0) credit_ = 0;  // an idle line does not bank bandwidth
    last_ = now;
  }
  TextPort& inner_;
  Clock& clock_;
  long baud_;
  double credit_ = 0;
  uint32_t last_ = 0;
};

// Console lines from the script are typed into the console as if by a user,
// ahead of whatever the real port (pty) delivers.
class InjectingPort final : public TextPort {
 public:
  explicit InjectingPort(TextPort& inner) : inner_(inner) {}
  void push(const std::string& line) {
    for (char c : line) queue_.push_back(c);
    queue_.push_back('\n');
  }
  int read() override {
    if (!queue_.empty()) {
      const int c = static_cast<unsigned char>(queue_.front());
      queue_.pop_front();
      return c;
    }
    return inner_.read();
  }
  void write(const char* d, size_t n) override { inner_.write(d, n); }
  size_t writable() override { return inner_.writable(); }
  bool pending() const { return !queue_.empty(); }

 private:
  TextPort& inner_;
  std::deque<char> queue_;
};

bool parseArgs(int argc, char** argv, Options& o, std::string& err) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return err = a + " needs a value", false;
      out = argv[++i];
      return true;
    };
    if (a == "--arm") { if (!value(o.arm)) return false; }
    else if (a == "--script") { if (!value(o.script)) return false; }
    else if (a == "--replay") { if (!value(o.replay)) return false; }
    else if (a == "--console-out") { if (!value(o.console_out)) return false; }
    else if (a == "--settings") { if (!value(o.settings)) return false; }
    else if (a == "--ssc-out") { if (!value(o.ssc_out)) return false; }
    else if (a == "--pwm-out") { if (!value(o.pwm_out)) return false; }
    else if (a == "--remote-log") { if (!value(o.remote_log)) return false; }
    else if (a == "--realtime") o.realtime = true;
    else if (a == "--pair") o.pair = true;
    else if (a == "--boot-noise") o.boot_noise = true;
    else if (a == "--platform-warning") { if (!value(o.platform_warning)) return false; }
    else if (a == "--pty") {
      o.pty = o.realtime = true;
      if (i + 1 < argc && argv[i + 1][0] != '-') o.pty_link = argv[++i];
    } else if (a == "--console-baud") {
      std::string v;
      if (!value(v)) return false;
      char* end = nullptr;
      o.console_baud = std::strtol(v.c_str(), &end, 10);
      if (*end != '\0' || o.console_baud < 300 || o.console_baud > 4000000)
        return err = "--console-baud needs 300..4000000", false;
    } else if (a == "--duration") {
      std::string v;
      if (!value(v)) return false;
      char* end = nullptr;
      o.duration = std::strtof(v.c_str(), &end);
      if (*end != '\0' || !(o.duration > 0)) return err = "--duration needs seconds > 0", false;
    } else {
      return err = "unknown option " + a, false;
    }
  }
  if (o.script.empty() == o.replay.empty()) return err = "give --script or --replay", false;
  if (!o.replay.empty() && o.realtime) return err = "--replay runs as fast as possible (no --pty/--realtime)", false;
  if (!findArm(o.arm.c_str())) return err = "unknown arm '" + o.arm + "'", false;
  return true;
}

// Replay: exactly one control tick per recorded tick, at its recorded time.
int runReplay(const Options& opt) {
  ReplayInput in;
  std::string err;
  if (!parseReplay(opt.replay, in, err)) {
    std::fprintf(stderr, "twin: %s\n", err.c_str());
    return 2;
  }
  TwinClock clock(false);
  clock.advance(in.ticks.front().t_ms);
  ReplayRemote remote(in);
  FileStore store("");  // replay never touches saved settings
  SerialCapture serial(clock, opt.ssc_out);
  StreamPort base(opt.console_out);
  InjectingPort port(base);
  AppPorts ports{clock, remote, port, store, opt.ssc_out.empty() ? nullptr : &serial, nullptr, 16};
  AppInfo info{"0.1.0+twin", opt.arm.c_str(), 0};  // no link budget: every record is kept
  static Application app(ports, info);
  app.begin(false);
  if (in.has_init) app.restorePose(in.init.q, static_cast<Mode>(in.init.mode), in.init.gripper);
  for (size_t i = 0; i < in.ticks.size() && !g_stop; ++i) {
    const ReplayTick& t = in.ticks[i];
    const uint32_t now = clock.millis();
    if (t.t_ms > now) clock.advance(t.t_ms - now);
    for (const std::string& line : t.console_before) port.push(line);
    for (int guard = 0; port.pending() && guard < 100000; ++guard) app.serviceConsole();
    app.serviceConsole();  // the last line's reply
    if (t.sync) app.restorePose(t.pose.q, static_cast<Mode>(t.pose.mode), t.pose.gripper, true);
    remote.select(i);
    const uint32_t before = app.stats().ticks;
    for (int guard = 0; app.stats().ticks == before && guard < 100000; ++guard) {
      app.poll();
      if (app.stats().ticks == before) clock.advance(1);  // recorded tick came early
    }
  }
  for (const std::string& line : in.console_after) port.push(line);
  for (int k = 0; k < 4; ++k) app.poll();  // let trailing console lines run
  serial.flush();
  return 0;
}

}  // namespace

// The operator's tables (button map and LEDs) as Markdown, straight from
// the teleop code: the README embeds this output and a test keeps it equal.
int printControls() {
  size_t n = 0;
  const ButtonMapRow* rows = buttonMapRows(&n);
  std::printf("| control | Cartesian | Spherical | Joint |\n|---|---|---|---|\n");
  for (size_t i = 0; i < n; ++i)
    std::printf("| %s | %s | %s | %s |\n", rows[i].control, rows[i].cartesian, rows[i].spherical, rows[i].joint);
  const LedRow* leds = ledRows(&n);
  std::printf("\n| state | LEDs (1 2 3 4; 3 is always on in accelerometer mode) |\n|---|---|\n");
  for (size_t i = 0; i < n; ++i) std::printf("| %s | `%s` |\n", leds[i].state, leds[i].leds);
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--print-controls") == 0) return printControls();
  Options opt;
  std::string err;
  if (!parseArgs(argc, argv, opt, err)) return usage(err.c_str());
  if (!opt.replay.empty()) return runReplay(opt);
  std::vector<ScriptEvent> events;
  if (!parseScript(opt.script, events, err)) {
    std::fprintf(stderr, "twin: %s\n", err.c_str());
    return 2;
  }
  signal(SIGINT, onSignal);
  signal(SIGTERM, onSignal);
  signal(SIGPIPE, SIG_IGN);

  TwinClock clock(opt.realtime);
  ScriptedRemote remote(std::move(events), opt.remote_log);
  FileStore store(opt.settings);
  SerialCapture serial(clock, opt.ssc_out);
  PwmCapture pwm(clock, opt.pwm_out);

  std::unique_ptr<TextPort> base;
  if (opt.pty) {
    auto p = std::make_unique<PtyPort>(opt.pty_link);
    if (!p->ok()) {
      std::fprintf(stderr, "twin: cannot open a pty\n");
      return 1;
    }
    std::printf("console: %s\n", p->slavePath().c_str());
    std::fflush(stdout);
    base = std::move(p);
  } else {
    base = std::make_unique<StreamPort>(opt.console_out);
  }
  std::unique_ptr<TextPort> limited;
  if (opt.console_baud > 0) limited = std::make_unique<BaudLimitedPort>(*base, clock, opt.console_baud);
  std::unique_ptr<TextPort> noisy;
  if (opt.boot_noise) noisy = std::make_unique<Esp32ConsoleNoise>(limited ? *limited : *base);
  InjectingPort port(noisy ? *noisy : limited ? *limited : *base);

  AppPorts ports{clock, remote, port, store,
                 opt.ssc_out.empty() ? nullptr : &serial,
                 opt.pwm_out.empty() ? nullptr : &pwm, 16};
  AppInfo info{"0.1.0+twin", opt.arm.c_str(),
               opt.console_baud > 0 ? static_cast<uint32_t>(opt.console_baud) : kConsoleBaud,
               opt.platform_warning.empty() ? nullptr : opt.platform_warning.c_str()};
  static Application app(ports, info);  // static: a few KiB, like on the device
  app.begin(opt.pair);

  const uint32_t end_ms = opt.duration > 0 ? static_cast<uint32_t>(opt.duration * 1000.f)
                                           : (opt.pty ? UINT32_MAX : remote.endMs());
  while (!g_stop) {
    const uint32_t now = clock.millis();
    if (now >= end_ms) break;
    for (const std::string& line : remote.takeConsoleLines()) port.push(line);
    app.poll();
    const uint32_t wait = app.msUntilNextTick();
    if (opt.realtime) {
      usleep(wait > 0 ? 1000 : 200);  // 1 ms granularity keeps the console responsive
    } else {
      clock.advance(wait > 0 ? wait : 1);
    }
  }
  serial.flush();
  pwm.flush();
  return 0;
}
