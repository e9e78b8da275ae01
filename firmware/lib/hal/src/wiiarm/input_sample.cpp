#include "wiiarm/input_sample.h"

namespace wiiarm {

const char* inputDeviceName(InputDevice d) {
  switch (d) {
    case InputDevice::kNone: return "none";
    case InputDevice::kWiiRemote: return "wii_remote";
    case InputDevice::kWiiNunchuk: return "wii_nunchuk";
    case InputDevice::kGamepad: return "gamepad";
  }
  return "none";
}

const char* wiiButtonName(int bit) {
  static const char* const kNames[kWiiButtonCount] = {"up", "down", "left",  "right", "a",    "b", "one",
                                                      "two", "plus", "minus", "home", "c", "z"};
  return bit >= 0 && bit < kWiiButtonCount ? kNames[bit] : "";
}

const char* padButtonName(int bit) {
  static const char* const kNames[kPadButtonCount] = {"up", "down", "left", "right", "south",  "east",
                                                      "west", "north", "l1", "r1", "l3", "r3",
                                                      "select", "start", "system", "capture"};
  return bit >= 0 && bit < kPadButtonCount ? kNames[bit] : "";
}

static_assert(kBtnZ == 1u << (kWiiButtonCount - 1), "names for every Wii Remote and Nunchuk bit");
static_assert(kPadCapture == 1u << (kPadButtonCount - 1), "names for every gamepad bit");

}  // namespace wiiarm
