// The governor (safety_governor.h) over recording sinks, as the application
// drives it: the arm file's speeds, one drive() per 10 ms tick.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <vector>

#include "../test_servo_out/servo_test_support.h"
#include "wiiarm/safety_governor.h"

namespace wiiarm {
namespace testing {

// The arm file's speeds, as the application gives them with the defaults.
inline MotionBounds boundsOf(const ArmDescriptor& arm) {
  JointArray v{};
  for (int i = 0; i < arm.joints; ++i) v[i] = arm.joint[i].max_speed;
  return motionBoundsFor(arm, v, arm.gripper.present ? arm.gripper.speed : 0.f, 300);
}

// Every Mini SSC command of one write: channel -> position.
inline std::map<int, int> commandsOf(const std::vector<uint8_t>& b) {
  std::map<int, int> m;
  for (size_t i = 0; i + 2 < b.size(); i += 3) m[b[i + 1]] = b[i + 2];
  return m;
}

struct Rig {
  RecordingSerial serial;
  SafetyGovernor out{&serial, nullptr};
  ServoMap map = servoMapOf(kArmLynx6);
  ServoOutputConfig cfg;
  MotionBounds bounds = boundsOf(kArmLynx6);
  std::map<int, int> pos;  // what the board holds
  explicit Rig(uint32_t baud = 115200, OutputKind kind = OutputKind::kMiniSsc) : cfg(cfgOf(kind, baud)) {
    EXPECT_EQ(configure(), ConfigError::kNone);
  }
  ConfigError configure() { return out.configure(map, cfg, bounds); }
  std::map<int, int> tick(const JointArray& q, float g = 0.f) {
    serial.clear();
    out.drive(q, g, false);
    const auto sent = commandsOf(serial.bytes);
    for (const auto& kv : sent) pos[kv.first] = kv.second;
    return sent;
  }
};

}  // namespace testing
}  // namespace wiiarm
