// Orientation hold: which tool axis the pose task (ik_engine.h stepPose)
// is asked for while the operator moves the target. Pure functions over a
// small plain state that is part of the teleop state.
//
// What an arm can hold depends on its wrist:
//  - kNone: no joint the IK moves tilts the tool axis (hasWrist(): the Kesla
//    crane, whose last joint is the telescopic extension). Not offered.
//  - kApproach: a wrist that tilts the tool, but fewer joints than the task
//    has rows (Lynx 6 and Workpartner: 4 IK joints for 3 position + 2 axis
//    rows). The arm is a yaw joint about a vertical axis carrying a planar
//    chain, so the tool axis always lies in the vertical plane through that
//    axis and the tool: its azimuth is the waist's, only its angle in that
//    plane -- the approach angle -- is the wrist's. That angle is what is
//    held; the desired axis is rebuilt each tick in the plane of the target
//    (where the waist is going), so the axis rows never ask the waist for
//    anything the position rows do not: no conflict, no lag.
//  - kFree: as many joints as rows (or more): the whole axis is held fixed
//    in the base frame, pitch and yaw turn it.
//
// The operator turns the held axis at a rate (tool pitch: tip up +, tool
// yaw: to the left +); it never runs more than kMaxLead ahead of where the
// tool really points (a wrist at its limit, an unreachable axis), so
// turning back acts at once, as the target clamp does for position.
#pragma once

#include <cstdint>

#include "wiiarm/arm_descriptor.h"
#include "wiiarm/ik_engine.h"

namespace wiiarm {

enum class AxisHoldKind : uint8_t { kNone = 0, kApproach = 1, kFree = 2 };

// What the arm is, for the hold (constant per arm).
struct AxisHoldGeometry {
  AxisHoldKind kind = AxisHoldKind::kNone;
  float yaw_origin[2] = {0.f, 0.f};  // kApproach: where the vertical yaw axis meets the xy plane
};

// The state of a hold (plain data: part of the teleop snapshot).
struct AxisHoldState {
  float approach = 0.f;  // kApproach: angle from the outward horizontal toward up in the arm's plane, rad
  float azimuth = 0.f;   // kApproach: the arm's plane, rad (kept while the target is on the yaw axis)
  float axis[3] = {0.f, 0.f, 1.f};  // the desired axis (kFree: the held one), unit, base frame
};

// The lead of the held axis over the real one that turning may build up.
constexpr float kMaxLead = 0.2618f;  // 15 deg
// Below this distance from the yaw axis the target's azimuth is undefined.
constexpr float kMinYawRadius = 1e-4f;

AxisHoldGeometry axisHoldGeometry(const ArmDescriptor& arm, const IkEngine& engine, uint8_t ik_mask);

// Start holding: the tool axis now (unit) with the target where it is.
void captureAxis(AxisHoldState& h, const AxisHoldGeometry& g, const float tool_axis[3], const float target[3]);

// One tick: turn the held axis by the operator's increments (rad; yaw is
// ignored unless kFree), limited by the lead over tool_axis; writes the
// axis to ask the solver for (unit) into h.axis.
void steerAxis(AxisHoldState& h, const AxisHoldGeometry& g, const float target[3], const float tool_axis[3],
               float dpitch, float dyaw);

// Angle between two unit vectors, rad (robust near 0 and pi).
float angleBetween(const float a[3], const float b[3]);
// The approach angle of an axis in the vertical plane of azimuth az.
float approachOf(const float axis[3], float az);

}  // namespace wiiarm
