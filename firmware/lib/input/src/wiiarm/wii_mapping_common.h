// What the Wii Remote's own buttons do, with or without a Nunchuk (the
// remote keeps its meaning when one is plugged in).
#pragma once

#include <cstdint>

#include "wiiarm/input_sample.h"
#include "wiiarm/operator_intent.h"

namespace wiiarm {

inline uint16_t wiiActions(uint32_t pressed) {
  uint16_t a = 0;
  if (pressed & kBtnHome) a |= kActHoldToggle;
  if (pressed & kBtnMinus) a |= kActNextMode;
  if (pressed & kBtnPlus) a |= kActHome;
  if (pressed & kBtnOne) a |= kActRecenter;
  if (pressed & kBtnTwo) a |= kActOrientToggle;
  return a;
}

// Holding 1 with orientation hold on turns tilt into aiming the tool (the
// press itself re-centres, so aiming starts from the pose the remote has).
inline bool wiiAiming(uint32_t buttons, const MapContext& ctx) {
  return ctx.orientation_hold && ctx.mode != Mode::Joint && (buttons & kBtnOne) != 0;
}

// The controls-table text of that modifier.
constexpr const char* kAimText = "aim the tool (pitch: nose up +, yaw: roll left +); the target stays";

}  // namespace wiiarm
