// The device console: a line protocol over a byte stream (PROTOCOL.md).
// Commander-style: bytes go in through feed() or poll() and replies come out
// through TextPort, so the whole protocol runs in native tests with a fake
// port, store and delegate. The console owns the settings and the parameter
// table; everything else it asks of the application through ConsoleDelegate.
//
// Never blocks: replies go into a fixed output buffer that is drained as
// fast as TextPort::writable() allows; while a reply is pending no further
// input is read (the port's receive buffer holds it), and telemetry records
// that would interleave with a reply are dropped and counted. `save` starts
// the store's write and replies when the store reports completion; input
// waits meanwhile, the control loop does not.
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/arm_descriptor.h"
#include "wiiarm/control_mode.h"  // Mode, modeName
#include "wiiarm/hal.h"
#include "wiiarm/param_table.h"
#include "wiiarm/settings.h"
#include "wiiarm/telemetry.h"

namespace wiiarm {

constexpr int kConsoleProtocolVersion = 1;
constexpr size_t kConsoleLineSize = 96;     // longest accepted line is 95 bytes
constexpr size_t kConsoleOutSize = 1536;    // one reply plus its event lines
constexpr size_t kConsoleEventQueue = 512;  // events raised while a long reply streams
constexpr int kStatusMaxWarnings = 4;
// A store that has not reported a `save` after this long gets an error
// reply (the console cannot wait forever); the write is not retried.
constexpr uint32_t kSaveReplyTimeoutMs = 10000;

// What `status` reports; the application fills it in.
struct ConsoleStatus {
  Mode mode = Mode::Cartesian;
  bool hold = false;
  bool connected = false;
  bool pairing = false;       // pairing window open
  float q[kMaxJoints] = {};   // joints() values are reported
  float target[3] = {};
  float ee[3] = {};
  float gripper = 0.f;
  uint16_t flags = 0;         // TeleopOutput::flags (TeleopFlag), as in telemetry
  uint32_t late_ticks = 0;    // control ticks that ran more than a period late
  uint8_t warning_count = 0;
  const char* warnings[kStatusMaxWarnings] = {};  // static strings
};

class ConsoleDelegate {
 public:
  virtual ~ConsoleDelegate() = default;
  // One parameter was set (validated and already in Console::settings()).
  virtual void onParamChanged(const char* name) = 0;
  // All settings were replaced (load, defaults, arm); re-apply everything.
  // arm_changed: Console::arm() is another arm (rebuild the solver).
  virtual void onSettingsReplaced(bool arm_changed) = 0;
  virtual void fillStatus(ConsoleStatus& out) = 0;
  // false: refused (the console replies "err refused").
  virtual bool setMode(Mode mode) = 0;
  virtual bool setHold(bool on) = 0;
  virtual bool goHome() = 0;
  virtual bool openPairing() = 0;
};

struct ConsoleConfig {
  const char* firmware_version = "";
  uint32_t baud = kConsoleBaud;  // link speed for the telemetry budget; 0 = unknown (no budget)
  // Normally findArm, armCount and armAt of arm_registry.h.
  ArmFinder find_arm = nullptr;
  int (*arm_count)() = nullptr;
  const ArmDescriptor& (*arm_at)(int) = nullptr;
};

class Console {
 public:
  // fallback_arm: used until begin(), and whenever no usable record is stored.
  Console(TextPort& port, SettingsStore& store, ConsoleDelegate& delegate, const ConsoleConfig& config,
          const ArmDescriptor& fallback_arm);
  Console(const Console&) = delete;
  Console& operator=(const Console&) = delete;

  // Loads the stored settings (or defaults plus a warning), starts telemetry
  // if tlm.boot, and emits a boot event. Does not call the delegate.
  LoadResult begin(uint32_t now_ms);
  // Drains pending output, then reads and executes input lines.
  void poll(uint32_t now_ms);
  // Feeds bytes as if read from the port; returns how many were consumed
  // (fewer than len only while a reply is waiting for the port).
  size_t feed(const char* data, size_t len, uint32_t now_ms);
  // Writes as much pending output as the port takes now.
  void flush();
  // Output (reply, stream or events) still waiting for the port.
  bool busy() const;
  // No input is read now: output waits, or a `save` waits for the store.
  bool waiting() const { return busy() || save_waiting_; }

  // An asynchronous event line: E {"t":now,"event":kind[,fields]}.
  // `fields` is JSON object content without braces, e.g. "\"mode\":\"joint\"".
  // Dropped (and counted) if the event buffer is full.
  void emitEvent(uint32_t now_ms, const char* kind, const char* fields);
  // Once per control tick; sends, skips (decimation/off) or drops the record.
  TelemetryWriter::Outcome telemetry(const TelemetryRecord& r);
  // The paired flag, stored under its own key (StoreKey::kPairing) as soon
  // as the store is free: the settings record is never written for it, so
  // unsaved tuning is not saved behind the user's back and a stored record
  // this firmware cannot use is kept. false: it cannot be stored (the stored
  // pairing record is of a newer firmware and is kept).
  bool setPaired(bool paired, uint32_t now_ms);

  const Settings& settings() const { return settings_; }
  // The stored settings record as last read or written ("ok", "migrated",
  // "empty", "newer_version", ...).
  LoadResult storedSettings() const { return stored_; }
  const ArmDescriptor& arm() const { return *arm_; }
  const ParamTable& table() const { return table_; }
  const TelemetryWriter& telemetryWriter() const { return tlm_; }
  uint32_t eventsDropped() const { return events_dropped_; }
  const char* warning() const { return warning_; }  // "" when none
  const char* pairingWarning() const { return pairing_warning_; }  // "" when none

 private:
  friend struct ConsoleCommands;

  void byte(char c);
  void endLine();
  void execute(char* line);

  char* lineStart(size_t& cap);  // free space at the end of out_
  TextOut beginLine();           // a reply line written into that space
  void commitLine(TextOut& t);   // appends '\n' or an internal error
  void replyErr(const char* code, const char* message);
  void replyOk(const char* text);

  // bt.paired is device state, not tuning: load, defaults and arm keep it.
  void applySettings(const Settings& s, const ArmDescriptor& arm);
  void setWarning(LoadResult r, const LoadDetail& d);
  void readPairing(const LoadDetail& settings_detail);
  void serviceStore();
  void finishSave(bool ok, const char* why);
  void announceSettings(const char* source);
  void configureTelemetry();
  void startParamsStream();
  void pumpStream();
  void moveEvents();

  TextPort& port_;
  SettingsStore& store_;
  ConsoleDelegate& delegate_;
  ConsoleConfig config_;
  const ArmDescriptor* fallback_;
  const ArmDescriptor* arm_;
  Settings settings_;
  ParamTable table_;
  TelemetryWriter tlm_;
  char warning_[224] = "";
  const char* pairing_warning_ = "";
  LoadResult stored_ = LoadResult::kEmpty;
  uint32_t now_ = 0;

  // The store: one write at a time, ours.
  enum class StoreOp : uint8_t { kNone, kSettings, kPairing };
  StoreOp inflight_ = StoreOp::kNone;
  bool save_waiting_ = false;  // a `save` awaits its reply (input paused)
  bool save_queued_ = false;   // ... and its record waits for the store to be free
  size_t save_len_ = 0;
  uint32_t save_started_ms_ = 0;
  uint8_t save_buf_[kSettingsMaxRecord];
  bool pairing_dirty_ = false;    // the flag waits to be stored
  bool pairing_writable_ = true;  // false: a framed but unusable pairing record is kept

  char line_[kConsoleLineSize];
  size_t line_len_ = 0;
  bool line_overflow_ = false;
  bool line_bad_char_ = false;

  char out_[kConsoleOutSize];
  size_t out_head_ = 0;
  size_t out_len_ = 0;
  int stream_next_ = -1;  // next params entry, count() = closing bracket, -1 = idle

  char evq_[kConsoleEventQueue];
  size_t evq_len_ = 0;
  uint32_t events_dropped_ = 0;
};

}  // namespace wiiarm
