// A standard Bluetooth gamepad (InputDevice::kGamepad): DualShock 4,
// DualSense, Switch Pro, Xbox Wireless, by button position (input_sample.h).
// Left stick: the horizontal plane; right stick: height and wrist; triggers:
// the gripper, as fast as they are pulled; Select / Start / System as the
// Wii Remote's - / + / Home.
#include "wiiarm/device_mapping.h"

namespace wiiarm {

namespace {

const ControlRow kRows[] = {
    {"left stick up / down", "x: forward + / back -", "radius r: out + / in -", "joint_mode[2] + / -"},
    {"left stick left / right", "y: left + / right -", "theta: CCW from above + / CW -", "joint_mode[0] + / -"},
    {"right stick up / down", "z: up + / down -", "phi elevation: up + / down -", "joint_mode[1] + / -"},
    {"right stick right / left", "wrist rotate + / -", "wrist rotate + / -", "wrist rotate + / -", kNeedsWristRotate},
    {"L2 / R2 (pull)", "gripper open / close, faster the further pulled", "gripper open / close, faster the further pulled",
     "gripper open / close, faster the further pulled", kNeedsGripper},
    {"L1 / R1 (hold)", "-", "-", "joint_mode[3] - / +"},
    {"d-pad up / down, orientation hold on", "tool pitch: up + / down -", "tool pitch: up + / down -", "-", kNeedsWrist},
    {"d-pad left / right, orientation hold on", "tool yaw: left + / right -", "tool yaw: left + / right -", "-", kNeedsWrist | kNeedsToolYaw},
    {"South (Xbox A, PlayStation Cross, Switch B)", "re-center target on the end effector",
     "re-center target on the end effector", "-"},
    {"East (Xbox B, PlayStation Circle, Switch A)", "orientation hold on / off", "orientation hold on / off", "-", kNeedsWrist},
    {"Select (Xbox View, PlayStation Share / Create, Switch -)", "next mode: spherical", "next mode: joint",
     "next mode: cartesian"},
    {"Start (Xbox Menu, PlayStation Options, Switch +)", "go to home pose (again: cancel)",
     "go to home pose (again: cancel)", "go to home pose (again: cancel)"},
    {"System (Xbox, PS or Home button)", "emergency hold on / off", "emergency hold on / off",
     "emergency hold on / off"},
};

uint16_t actions(uint32_t pressed) {
  uint16_t a = 0;
  if (pressed & kPadSystem) a |= kActHoldToggle;
  if (pressed & kPadSelect) a |= kActNextMode;
  if (pressed & kPadStart) a |= kActHome;
  if (pressed & kPadSouth) a |= kActRecenter;
  if (pressed & kPadEast) a |= kActOrientToggle;
  return a;
}

float stick(const InputSample& s, int axis) { return shapeAxis(s.axes[axis], kStickDead, kStickFull); }
float trigger(const InputSample& s, int axis) { return shapeAxis(s.axes[axis], kTriggerDead, kTriggerFull); }

bool analogHeld(const InputSample& s) {
  return stick(s, kAxisLX) != 0.f || stick(s, kAxisLY) != 0.f || stick(s, kAxisRX) != 0.f ||
         stick(s, kAxisRY) != 0.f || trigger(s, kAxisL2) != 0.f || trigger(s, kAxisR2) != 0.f;
}

void rates(const DeviceInputs& in, const MapContext& ctx, OperatorIntent& o) {
  const InputSample& s = in.sample;
  o.move[kMoveForward] = stick(s, kAxisLY);
  o.move[kMoveLeft] = -stick(s, kAxisLX);
  o.move[kMoveUp] = stick(s, kAxisRY);
  o.wrist = stick(s, kAxisRX);
  o.gripper = clampRate(trigger(s, kAxisR2) - trigger(s, kAxisL2));
  if (ctx.mode == Mode::Joint) o.move[kMoveAux] = buttonPair(s.buttons, kPadR1, kPadL1);
  if (ctx.orientation_hold && ctx.mode != Mode::Joint) {
    o.tool_pitch = buttonPair(s.buttons, kPadUp, kPadDown);
    o.tool_yaw = buttonPair(s.buttons, kPadLeft, kPadRight);
  }
}

}  // namespace

extern const DeviceMapping kGamepadMapping = {
    InputDevice::kGamepad, "Gamepad", false, 0u, &actions, nullptr, &analogHeld, &rates,
    kRows, sizeof(kRows) / sizeof(kRows[0]),
};

}  // namespace wiiarm
