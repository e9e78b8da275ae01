#include "wiiarm/device_mapping.h"

#include <cmath>

namespace wiiarm {

extern const DeviceMapping kWiiRemoteMapping;  // wii_remote_mapping.cpp
extern const DeviceMapping kNunchukMapping;    // nunchuk_mapping.cpp
extern const DeviceMapping kGamepadMapping;    // gamepad_mapping.cpp

namespace {
const DeviceMapping* const kAll[] = {&kWiiRemoteMapping, &kNunchukMapping, &kGamepadMapping};
}  // namespace

const DeviceMapping* deviceMapping(InputDevice d) {
  for (const DeviceMapping* m : kAll)
    if (m->device == d) return m;
  return nullptr;
}

const DeviceMapping* const* deviceMappings(size_t* count) {
  if (count) *count = sizeof(kAll) / sizeof(kAll[0]);
  return kAll;
}

float shapeAxis(int16_t raw, float dead, float full) {
  const float v = float(raw) / float(kAxisFullScale);
  const float mag = std::fabs(v);
  if (!(mag > dead)) return 0.f;
  const float width = full - dead;
  const float r = width > 0.f ? (mag - dead) / width : 1.f;
  const float s = r >= 1.f ? 1.f : r;
  return v < 0.f ? -s : s;
}

}  // namespace wiiarm
