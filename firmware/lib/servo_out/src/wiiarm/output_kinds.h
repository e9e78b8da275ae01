// The servo outputs the firmware can drive (setting out.kind), in ONE table:
// for each kind its name, the sink it needs from the target, the unit it
// encodes, what it can address, its worst-case sizes and its encoder. The
// outputs (servo_output.h), the console's parameter table and the host's
// bounds all read this table; a new board is one OutputKind value, one row
// here (indexed by that value: the static_asserts check) and its encoder's
// tests.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "wiiarm/servo_encoders.h"

namespace wiiarm {

enum class OutputKind : uint8_t { kNone = 0, kMiniSsc = 1, kSsc32 = 2, kPwm = 3 };
constexpr int kOutputKindCount = 4;

enum class OutputSink : uint8_t { kNone = 0, kSerial, kPwm };

struct OutputEncoder {
  OutputKind kind;
  const char* name;            // the setting's value, e.g. "mini_ssc"
  OutputSink sink;             // what the target must provide (hal.h ServoSerial / ServoPwm)
  bool raw;                    // encodes Mini SSC positions (true) or pulse widths (false)
  uint8_t max_channel;         // highest channel the protocol addresses (PWM: also below the target's count)
  uint8_t max_command_bytes;   // longest single command with its terminator (the budget's carry-over)
  uint16_t max_frame_bytes;    // longest tick (the serial buffer)
  EncodeFn encode;             // nullptr: nothing is driven
};

inline constexpr OutputEncoder kOutputEncoders[] = {
    {OutputKind::kNone, "none", OutputSink::kNone, true, 255, 0, 0, nullptr},
    {OutputKind::kMiniSsc, "mini_ssc", OutputSink::kSerial, true, mini_ssc::kMaxId,
     static_cast<uint8_t>(mini_ssc::kCommandBytes), static_cast<uint16_t>(mini_ssc::kMaxFrameBytes),
     &mini_ssc::encode},
    {OutputKind::kSsc32, "ssc32", OutputSink::kSerial, false, ssc32::kMaxChannel,
     static_cast<uint8_t>(ssc32::kMaxCommandBytes + 1), static_cast<uint16_t>(ssc32::kMaxFrameBytes),
     &ssc32::encode},
    {OutputKind::kPwm, "pwm", OutputSink::kPwm, false, 255, 0, 0, &pwm::encode},
};

constexpr bool outputTableIsIndexedByKind() {
  if (sizeof(kOutputEncoders) / sizeof(kOutputEncoders[0]) != kOutputKindCount) return false;
  for (int i = 0; i < kOutputKindCount; ++i)
    if (static_cast<int>(kOutputEncoders[i].kind) != i) return false;
  return true;
}
static_assert(outputTableIsIndexedByKind(), "kOutputEncoders: one row per OutputKind, row i is kind i");

// The row of a kind; an out-of-range value reads as kNone (drives nothing).
constexpr const OutputEncoder& outputEncoder(OutputKind k) {
  return static_cast<int>(k) < kOutputKindCount ? kOutputEncoders[static_cast<int>(k)] : kOutputEncoders[0];
}

// Every kind's name, in kind order (the console's enum parameter).
constexpr std::array<const char*, kOutputKindCount> outputKindNamesOf() {
  std::array<const char*, kOutputKindCount> names{};
  for (int i = 0; i < kOutputKindCount; ++i) names[i] = kOutputEncoders[i].name;
  return names;
}
inline constexpr std::array<const char*, kOutputKindCount> kOutputKindNames = outputKindNamesOf();

// The largest serial tick of any kind: the outputs' buffer.
constexpr size_t maxSerialFrameBytes() {
  size_t m = 0;
  for (const OutputEncoder& e : kOutputEncoders)
    if (e.max_frame_bytes > m) m = e.max_frame_bytes;
  return m;
}

const char* outputKindName(OutputKind k);  // "none", "mini_ssc", "ssc32", "pwm"
// Accepts the names above; returns false (and leaves *out) for anything else.
bool parseOutputKind(const char* name, OutputKind* out);

}  // namespace wiiarm
