// How the operator's velocity commands move the target point (the thesis'
// chapter 5: the remote moves a target, the end effector follows it): pure
// functions on float[3], SI units, no state.
#pragma once

namespace wiiarm {

// Keep the target within max_dist of the end effector (the operator never
// gets lost, DLS never sees a far target). max_dist <= 0 or not finite: no
// clamp. Returns true when the target was moved.
bool clampTargetToReach(float target[3], const float ee[3], float max_dist);

// Spherical mode: move the target in coordinates about `center`
//   r     = |target - center|
//   theta = atan2(dy, dx)            azimuth about the base z axis, CCW from above
//   phi   = atan2(dz, hypot(dx, dy)) elevation above the xy plane
// by (dr [m], dtheta [rad], dphi [rad]). phi may not be driven past
// +-kMaxElevation (theta is undefined at the poles) and r not below
// kMinRadius; a target already beyond those is left where it is rather
// than snapped (no jump). With all increments 0 the target is untouched.
constexpr float kMaxElevation = 1.4835299f;  // 85 deg
constexpr float kMinRadius = 0.01f;          // m
void sphericalMove(float target[3], const float center[3], float dr, float dtheta, float dphi);

}  // namespace wiiarm
