// libFuzzer target for everything the console reads from outside: bytes on
// the console line, blobs from the settings store, telemetry lines and
// number text. Beyond "no crash, no UB" (ASan + UBSan) it checks the
// properties the product relies on, and aborts when one breaks:
//   - whatever the input, the live settings always pass full validation;
//   - every output line is a reply (ok/err/JSON) or an async line (E/T),
//     every JSON line is valid JSON, and never more replies than input lines;
//   - a record decodeSettings accepts is valid and re-encodes to itself.
// Build and run: tests/fuzz/run.sh [seconds].
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "console_test_support.h"  // fakes and the JSON checker of the native suite
#include "wiiarm/base64.h"
#include "wiiarm/crc.h"
#include "wiiarm/number_text.h"
#include "wiiarm/param_table.h"
#include "wiiarm/telemetry.h"

using namespace wiiarm;

namespace {

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "property violated: %s\n", what);
    std::abort();
  }
}

// First byte picks the arm, second the port's write budget pattern; the
// rest is console input, fed in chunks whose sizes also come from the data.
void fuzzConsole(const uint8_t* data, size_t size) {
  if (size < 2) return;
  const ArmDescriptor& arm = armAt(data[0] % armCount());
  const uint8_t budget_mode = data[1];
  data += 2;
  size -= 2;
  test::FakePort port;
  test::FakeStore store;
  test::FakeDelegate del;
  del.refuse = budget_mode & 0x80;
  Console console(port, store, del, test::registryConfig(), arm);
  console.begin(0);
  InputRecord in;
  StateRecord st;
  st.joints = arm.joints;
  HealthRecord health;
  size_t lines_in = 0;
  uint32_t now = 1;
  for (size_t i = 0; i < size;) {
    // Budget: unlimited, or a small number of bytes per step (back-pressure path).
    port.budget = (budget_mode & 3) == 0 ? static_cast<size_t>(-1) : (budget_mode & 3) * 97u;
    const size_t chunk = 1 + (data[i] % 40);
    const size_t n = chunk < size - i ? chunk : size - i;
    const size_t used = console.feed(reinterpret_cast<const char*>(data + i), n, ++now);
    for (size_t k = 0; k < used; ++k)
      if (data[i + k] == '\n' || data[i + k] == '\r') ++lines_in;
    i += used;
    console.poll(++now);
    in.tick = static_cast<uint16_t>(now);
    console.telemetry(in, st, health);
    if (used)  // after each bit of input (not each drain step: keeps the target fast)
      check(ParamTable(console.arm()).validate(console.settings(), nullptr) == ParamError::kOk,
            "live settings invalid");
  }
  // Drain: the port becomes free, everything pending must come out.
  port.budget = static_cast<size_t>(-1);
  for (int k = 0; k < 1000 && console.busy(); ++k) console.flush();
  check(!console.busy(), "output never drained");
  check(!port.overrun, "wrote more than writable()");
  size_t replies = 0;
  for (const std::string& l : port.lines()) {
    const bool async = l.rfind("E ", 0) == 0 || l.rfind("T ", 0) == 0;
    const bool reply = l.rfind("ok", 0) == 0 || l.rfind("err ", 0) == 0 || l.rfind("{", 0) == 0;
    check(async || reply, "line is neither reply nor async");
    if (l[0] == '{') check(test::Json::valid(l), "reply JSON invalid");
    if (l[0] == 'E') check(test::Json::valid(l.substr(2)), "event JSON invalid");
    if (l[0] == 'T') {
      uint8_t frame[2048];
      check(parseTelemetryLine(l.data(), l.size(), frame, sizeof frame) > 0, "telemetry line unreadable");
    }
    replies += reply;
  }
  check(replies <= lines_in, "more replies than lines");
}

void checkAccepted(const uint8_t* buf, size_t len) {
  Settings s;
  if (decodeSettings(buf, len, &compiledArms(), s) != LoadResult::kOk) return;
  const ArmDescriptor* arm = findArm(s.arm);
  check(arm != nullptr, "accepted record names no arm");
  check(ParamTable(*arm).validate(s, nullptr) == ParamError::kOk, "accepted record invalid");
  uint8_t again[kSettingsMaxRecord];
  const size_t n = encodeSettings(s, again, sizeof again);
  Settings s2;
  check(n > 0 && decodeSettings(again, n, &compiledArms(), s2) == LoadResult::kOk, "re-encoding refused");
  check(std::memcmp(again, buf, n) == 0, "re-encoding differs");
}

// A valid record with bytes overwritten at data-chosen places, CRC resealed,
// so the fuzzer gets past the CRC into the value checks.
void fuzzPatchedRecord(const uint8_t* data, size_t size) {
  if (size < 1) return;
  const ArmDescriptor& arm = armAt(data[0] % armCount());
  uint8_t buf[kSettingsMaxRecord];
  const size_t n = encodeSettings(defaultSettings(arm), buf, sizeof buf);
  for (size_t i = 1; i + 1 < size; i += 2) buf[8 + data[i] % (n - 12)] = data[i + 1];
  const uint32_t c = crc::crc32(buf, n - 4);
  for (int i = 0; i < 4; ++i) buf[n - 4 + i] = static_cast<uint8_t>(c >> (8 * i));
  checkAccepted(buf, n);
}

void fuzzText(const uint8_t* data, size_t size) {
  uint8_t frame[2048];
  parseTelemetryLine(reinterpret_cast<const char*>(data), size, frame, sizeof frame);
  StateRecord st;
  decodeFrame(kStateLayout, data, size, &st);
  InputRecord in;
  decodeFrame(kInputAxesLayout, data, size, &in);
  SnapshotRecord snap;
  decodeFrame(kSnapshotLayout, data, size, &snap);
  uint8_t out[256];
  base64Decode(reinterpret_cast<const char*>(data), size, out, sizeof out);
  char text[64];
  const size_t n = size < sizeof text - 1 ? size : sizeof text - 1;
  std::memcpy(text, data, n);
  text[n] = '\0';
  double d;
  int64_t i;
  parseNumber(text, d);
  parseInteger(text, i);
  if (size >= 4) {  // any float formats to text that reads back to it
    float f;
    std::memcpy(&f, data, 4);
    char t[32];
    formatFloat(f, t, sizeof t);
    if (f == f && f - f == 0) {
      check(parseNumber(t, d) == NumberParse::kOk && static_cast<float>(d) == f, "float text round trip");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  switch (data[0] % 4) {
    case 0: fuzzConsole(data + 1, size - 1); break;
    case 1: checkAccepted(data + 1, size - 1); break;
    case 2: fuzzPatchedRecord(data + 1, size - 1); break;
    case 3: fuzzText(data + 1, size - 1); break;
  }
  return 0;
}
