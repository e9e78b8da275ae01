// "No heap after start-up": a whole console session (every command,
// parameter stream, save/load, events, telemetry) with every global
// operator new counted. The fakes here use fixed buffers so only the
// console itself could allocate. (The sources use no printf/strtod either,
// which would reach malloc inside newlib; see number_text.h.)
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>

#include "console_test_support.h"

namespace {
std::atomic<long> g_allocations{0};
}

// GCC 12 flags free() in a replaced operator delete as "mismatched"; it is
// the standard way to replace the pair.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace wiiarm {
namespace {

class StaticPort : public TextPort {
 public:
  char out[1 << 16];
  size_t len = 0;
  size_t budget = 200;  // small: exercises the streaming path too
  int read() override { return -1; }
  void write(const char* d, size_t n) override {
    for (size_t i = 0; i < n; ++i) out[(len + i) % sizeof out] = d[i];
    len += n;
  }
  size_t writable() override { return budget; }
};

class StaticStore : public SettingsStore {
 public:
  uint8_t blob[2][kSettingsMaxRecord];
  size_t n[2] = {0, 0};
  bool busy = false;
  size_t load(StoreKey key, uint8_t* buf, size_t max) override {
    const int k = static_cast<int>(key);
    const size_t m = n[k] < max ? n[k] : max;
    std::memcpy(buf, blob[k], m);
    return m;
  }
  bool beginSave(StoreKey key, const uint8_t* buf, size_t len) override {
    if (busy || len > kSettingsMaxRecord) return false;
    const int k = static_cast<int>(key);
    std::memcpy(blob[k], buf, len);
    n[k] = len;
    busy = true;
    return true;
  }
  SaveState pollSave() override {
    if (!busy) return SaveState::kIdle;
    busy = false;
    return SaveState::kDone;
  }
};

class QuietDelegate : public ConsoleDelegate {
 public:
  void onParamChanged(const char*) override {}
  void onSettingsReplaced(bool) override {}
  void fillStatus(ConsoleStatus& s) override { s.warning_count = 0; }
  bool setMode(Mode) override { return true; }
  bool setHold(bool) override { return true; }
  bool goHome() override { return true; }
  bool openPairing() override { return true; }
  void captureSnapshot(SnapshotRecord&) override {}
};

TEST(ConsoleNoHeap, SessionAllocatesNothing) {
  static StaticPort port;
  static StaticStore store;
  static QuietDelegate del;
  static Console console(port, store, del, test::registryConfig(), test::lynx());
  const char* session[] = {
      "help\n", "params\n", "get ik.lambda\n", "set ik.lambda 0.2\n", "set ik.lambda nan\n",
      "set j0.min 2\n", "save\n", "defaults\n", "load\n", "status\n", "telemetry on\n", "id\n",
      "mode joint\n", "hold on\n", "hold off\n", "home\n", "pair\n", "arms\n", "arm kesla2024\n",
      "params\n", "arm lynx6\n", "frobnicate\n", "\x01\x02garbage\n", "snapshot\n", "dictionary\n",
      "snapshot\n",
  };
  const long before = g_allocations.load();
  console.begin(0);
  InputRecord in;
  StateRecord st;
  st.joints = 5;
  HealthRecord health;
  uint32_t now = 1;
  for (const char* line : session) {
    size_t done = 0;
    const size_t n = std::strlen(line);
    while (done < n) {
      done += console.feed(line + done, n - done, ++now);
      console.poll(++now);
      console.telemetry(in, st, health);
    }
    for (int k = 0; k < 1000 && console.waiting(); ++k) console.poll(++now);
  }
  console.emitEvent(now, "mode", "\"mode\":\"joint\"");
  console.setPaired(true, now);
  console.flush();
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_GT(port.len, 20000u);  // it did talk
}

TEST(ConsoleNoHeap, CounterSeesAllocations) {
  const long before = g_allocations.load();
  void* v = ::operator new(16);
  ::operator delete(v);
  EXPECT_EQ(g_allocations.load(), before + 1);
}

}  // namespace
}  // namespace wiiarm
