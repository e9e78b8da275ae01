#include "wiiarm/silence_rule.h"

#include "wiiarm/device_mapping.h"

namespace wiiarm {

bool expectsReports(const InputSample& s) {
  const DeviceMapping* m = deviceMapping(s.device);
  if (m == nullptr) return false;
  if (m->uses_tilt && s.accel_valid) return true;
  if (m->analog_held != nullptr && m->analog_held(s)) return true;
  return m->streams && (s.buttons & kInputButtonMask) != 0;
}

LinkState inputLink(const InputSample& s, uint32_t now_ms, uint16_t timeout_ms) {
  if (!s.connected || deviceMapping(s.device) == nullptr) return LinkState::kDisconnected;
  if (!expectsReports(s)) return LinkState::kOk;
  const int32_t age = int32_t(now_ms - s.last_report_ms);
  return age > int32_t(timeout_ms) ? LinkState::kInputLost : LinkState::kOk;
}

}  // namespace wiiarm
