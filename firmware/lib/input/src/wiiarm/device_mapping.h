// One input device's control scheme: which of its controls raise which
// action and drive which rate (operator_intent.h), and the controls table
// the README shows for it. Each device is one DeviceMapping in its own file
// (wii_remote_mapping.cpp, nunchuk_mapping.cpp, gamepad_mapping.cpp); a new
// device is one more file and one entry in deviceMapping(). The mappings are
// stateless: InputMapper keeps the state (previous buttons, the tilt filter).
#pragma once

#include <cstddef>
#include <cstdint>

#include "wiiarm/input_sample.h"
#include "wiiarm/operator_intent.h"

namespace wiiarm {

// What a row needs of the arm. Wrist and tool yaw are about its Cartesian and
// spherical cells (a table for one arm says so instead of offering them);
// gripper and wrist rotate about the whole row (a table for an arm without
// them drops it: firmware/src/twin/controls_table.h).
enum ControlNeeds : uint8_t {
  kNeedsNothing = 0,
  kNeedsWrist = 1u << 0,        // orientation hold: a wrist that points the tool
  kNeedsToolYaw = 1u << 1,      // a wrist that also turns the tool's yaw (not the waist)
  kNeedsGripper = 1u << 2,      // the arm file's gripper
  kNeedsWristRotate = 1u << 3,  // the arm file's wrist_rotate joint
};

// One row of a controls table: the control and what it does in each mode.
struct ControlRow {
  const char* control;
  const char* cartesian;
  const char* spherical;
  const char* joint;
  uint8_t needs = kNeedsNothing;
};

// What a mapping sees on one tick.
struct DeviceInputs {
  const InputSample& sample;  // this tick's (between reports: the last report's content)
  const TiltCommand& tilt;    // the Wii Remote's tilt (invalid without accelerometer data)
  bool aiming;                // the device's aim modifier is active (rates steer the tool axis)
};

struct DeviceMapping {
  InputDevice device;
  const char* title;          // heading of its controls table, e.g. "Wii Remote"
  bool uses_tilt;             // steers with the Wii Remote's accelerometer
  uint32_t gripper_buttons;   // pressing these is not an interrupt (the gripper works while going home)
  // IntentAction bits for the buttons pressed this tick.
  uint16_t (*actions)(uint32_t pressed);
  // Whether the aim modifier is held: the motion inputs then steer the tool
  // axis instead of the target. nullptr: the device has none.
  bool (*aiming)(uint32_t buttons, const MapContext& ctx);
  // An analog control (stick, trigger) is away from rest: a device that
  // then falls silent has lost its input (its last report would go on
  // driving the arm). nullptr: none.
  bool (*analog_held)(const InputSample& s);
  // The rates of the intent (out is zero on entry).
  void (*rates)(const DeviceInputs& in, const MapContext& ctx, OperatorIntent& out);
  const ControlRow* rows;
  size_t row_count;
};

// The mapping of a device; nullptr for kNone or an unknown value.
const DeviceMapping* deviceMapping(InputDevice d);
// Every device with a mapping, in the order the README lists them.
const DeviceMapping* const* deviceMappings(size_t* count);

// Shared shaping, so every device feels the same.
//
// +1 / -1 / 0 from a pair of buttons (both held: they cancel).
inline float buttonPair(uint32_t buttons, uint32_t plus, uint32_t minus) {
  return float((buttons & plus) ? 1 : 0) - float((buttons & minus) ? 1 : 0);
}
// An axis (full scale kAxisFullScale) as a rate: 0 within dead (a fraction of
// full scale: stick drift and a worn centre), then linear to +-1 at full
// (sticks that never reach the end of their range still give full speed).
float shapeAxis(int16_t raw, float dead, float full);
// A stick as the mappings use it: dead zone 15 %, full speed at 90 % of the
// range (the Nunchuk's stick reaches only ~75 % of it: full at 65 %).
constexpr float kStickDead = 0.15f;
constexpr float kStickFull = 0.90f;
constexpr float kNunchukStickFull = 0.65f;
// Triggers rest at 0: a small dead zone, full speed when fully pulled.
constexpr float kTriggerDead = 0.05f;
constexpr float kTriggerFull = 0.95f;
// Into [-1, 1]; NaN becomes 0.
inline float clampRate(float v) { return v > 1.f ? 1.f : (v < -1.f ? -1.f : (v == v ? v : 0.f)); }

}  // namespace wiiarm
