// For every arm in the generated all_arms.h: the firmware's own settings
// path, exactly as the device runs it at boot and on `set`/`save`:
//   defaultSettings(arm)  -> ParamTable::validate (what `set` checks, value by
//   value and between values) -> encodeSettings -> decodeSettings (what the
//   next boot reads back) -> the decoded record equals the defaults,
// and the defaults hold the arm file's values unchanged (teleop's
// sanitized() would silently swap a bad one for its own default).
// Prints one line per arm: "<name> ok" or "<name> FAIL <why>"; exit 1 if any failed.
// Built and run by tests/host/test_firmware_accepts_arms.py.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "wiiarm/generated/all_arms.h"
#include "wiiarm/param_table.h"
#include "wiiarm/settings.h"

using namespace wiiarm;

namespace {


bool same(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The first field of the defaults that is not the arm file's value, or nullptr.
const char* changedField(const ArmDescriptor& arm, const Settings& s) {
  if (!same(s.lambda, arm.defaults.lambda)) return "ik.lambda";
  if (!same(s.max_target_distance, arm.defaults.max_target_distance)) return "ik.max_dist";
  if (!same(s.teleop.linear_speed, arm.defaults.linear_speed)) return "speed.linear";
  if (!same(s.teleop.angular_speed, arm.defaults.angular_speed)) return "speed.angular";
  if (!same(s.teleop.prismatic_speed, arm.defaults.prismatic_speed)) return "speed.prismatic";
  if (arm.gripper.present && !same(s.teleop.gripper_speed, arm.gripper.speed)) return "speed.gripper";
  for (int j = 0; j < arm.joints; ++j) {
    const JointSpec& js = arm.joint[j];
    const JointSettings& o = s.joint[j];
    if (js.limited && (!same(o.min, js.min) || !same(o.max, js.max))) return "limits";
    if (!same(o.max_speed, js.max_speed)) return "vmax";
    if (!same(o.q_a, js.servo.q_a) || !same(o.q_b, js.servo.q_b)) return "q_a/q_b";
    if (o.raw_a != js.servo.raw_a || o.raw_b != js.servo.raw_b) return "raw_a/raw_b";
    if (o.us_a != js.servo.us_a || o.us_b != js.servo.us_b) return "us_a/us_b";
  }
  return nullptr;
}

// Every parameter the same, bit for bit (the structs' padding may differ).
bool sameValues(const ParamTable& table, const Settings& a, const Settings& b) {
  if (std::strcmp(a.arm, b.arm) != 0 || a.joints != b.joints) return false;
  for (int i = 0; i < table.count(); ++i)
    if (param_layout::rawBits(a, i) != param_layout::rawBits(b, i)) return false;
  return true;
}

}  // namespace

int main() {
  int failed = 0;
  for (int i = 0; i < kArmCount; ++i) {
    const ArmDescriptor& arm = *kAllArms[i];
    const ArmRegistry one(&kAllArms[i], 1);  // the settings record names its arm: find this one
    const ParamTable table(arm);
    const Settings& s = table.defaults();
    char msg[160] = "";
    TextOut m(msg, sizeof msg - 1);
    const char* why = nullptr;
    const ParamError e = table.validate(s, &m);
    msg[m.size() < sizeof msg - 1 ? m.size() : sizeof msg - 1] = '\0';
    uint8_t buf[kSettingsMaxRecord];
    size_t n = 0;
    Settings back;
    LoadResult r = LoadResult::kEmpty;
    if (e != ParamError::kOk) {
      why = paramErrorCode(e);
    } else if ((why = changedField(arm, s)) != nullptr) {
      std::snprintf(msg, sizeof msg, "defaults do not hold the arm file's value");
    } else if ((n = encodeSettings(s, buf, sizeof buf)) == 0) {
      why = "encode";
    } else if ((r = decodeSettings(buf, n, &one, back)) != LoadResult::kOk) {
      why = loadResultName(r);
      std::snprintf(msg, sizeof msg, "a saved record of the defaults is refused at boot");
    } else if (!sameValues(table, back, s)) {
      why = "round_trip";
      std::snprintf(msg, sizeof msg, "the record read back differs from the defaults");
    }
    if (why) {
      std::printf("%s FAIL %s %s\n", arm.name, why, msg);
      ++failed;
    } else {
      std::printf("%s ok\n", arm.name);
    }
  }
  return failed ? 1 : 0;
}
