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

}  // namespace wiiarm
