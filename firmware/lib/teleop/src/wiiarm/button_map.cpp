#include "wiiarm/button_map.h"

#include "wiiarm/remote_state.h"

namespace wiiarm {

namespace {
const ButtonMapRow kRows[] = {
    {"tilt pitch (nose up +)", "z: up +", "phi elevation: up +", "joint_mode[1] +"},
    {"tilt roll (left side down +)", "y: left +", "theta azimuth about base z: CCW from above +",
     "joint_mode[0] +"},
    {"d-pad up / down", "x: forward + / back -", "radius r: out + / in -", "joint_mode[2] + / -"},
    {"d-pad right / left", "wrist rotate + / -", "wrist rotate + / -", "wrist rotate + / -"},
    {"A (hold)", "gripper open", "gripper open", "gripper open"},
    {"B (hold)", "gripper close", "gripper close", "gripper close"},
    {"1", "re-center target on the end effector", "re-center target on the end effector",
     "joint_mode[3] -"},
    {"2", "-", "-", "joint_mode[3] +"},
    {"- (minus)", "next mode: spherical", "next mode: joint", "next mode: cartesian"},
    {"+ (plus)", "go to home pose (again: cancel)", "go to home pose (again: cancel)",
     "go to home pose (again: cancel)"},
    {"Home", "emergency hold on / off", "emergency hold on / off", "emergency hold on / off"},
};

const LedRow kLedTable[] = {
    {"cartesian", kLedsCartesian, "1 . (3) ."},
    {"spherical", kLedsSpherical, ". 2 (3) ."},
    {"joint", kLedsJoint, ". . (3) 4"},
    {"going home", kLedsHoming, "1 . (3) 4"},
    {"emergency hold", kLedsHold, "1 2 (3) 4"},
};
}  // namespace

const char* buttonName(int bit) {
  static const char* const kNames[kButtonCount] = {"up",  "down", "left", "right", "a",   "b",
                                                   "one", "two",  "plus", "minus", "home"};
  return bit >= 0 && bit < kButtonCount ? kNames[bit] : "";
}

const char* inputDeviceName(InputDevice d) {
  switch (d) {
    case InputDevice::kNone: return "none";
    case InputDevice::kWiiRemote: return "wii_remote";
    case InputDevice::kWiiNunchuk: return "wii_nunchuk";
    case InputDevice::kGamepad: return "gamepad";
  }
  return "none";
}

const char* modeName(Mode m) {
  switch (m) {
    case Mode::Cartesian: return "cartesian";
    case Mode::Spherical: return "spherical";
    case Mode::Joint: return "joint";
  }
  return "?";
}

Mode nextMode(Mode m) {
  switch (m) {
    case Mode::Cartesian: return Mode::Spherical;
    case Mode::Spherical: return Mode::Joint;
    case Mode::Joint: return Mode::Cartesian;
  }
  return Mode::Cartesian;
}

uint8_t modeLeds(Mode m) {
  switch (m) {
    case Mode::Cartesian: return kLedsCartesian;
    case Mode::Spherical: return kLedsSpherical;
    case Mode::Joint: return kLedsJoint;
  }
  return kLedsCartesian;
}

const ButtonMapRow* buttonMapRows(size_t* count) {
  if (count) *count = sizeof(kRows) / sizeof(kRows[0]);
  return kRows;
}

const LedRow* ledRows(size_t* count) {
  if (count) *count = sizeof(kLedTable) / sizeof(kLedTable[0]);
  return kLedTable;
}

}  // namespace wiiarm
