#include "wiiarm/tool_axis_hold.h"

#include <cmath>

#include "wiiarm/arm_model.h"

namespace wiiarm {

namespace {

constexpr float kPi = 3.14159265358979f;

float wrapPi(float a) {
  while (a > kPi) a -= 2.f * kPi;
  while (a <= -kPi) a += 2.f * kPi;
  return a;
}

void cross(const float a[3], const float b[3], float out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

float norm(const float v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// v rotated about the unit axis k by angle t (Rodrigues).
void rotate(const float v[3], const float k[3], float t, float out[3]) {
  const float c = std::cos(t), s = std::sin(t);
  float kxv[3];
  cross(k, v, kxv);
  const float kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
  for (int i = 0; i < 3; ++i) out[i] = v[i] * c + kxv[i] * s + k[i] * kv * (1.f - c);
}

void normalizeInPlace(float v[3]) {
  const float n = norm(v);
  if (n > 0.f && std::isfinite(n))
    for (int i = 0; i < 3; ++i) v[i] /= n;
}

// The plane of the target, about the yaw axis (kept when undefined).
float azimuthOf(const AxisHoldGeometry& g, const float target[3], float previous) {
  const float dx = target[0] - g.yaw_origin[0], dy = target[1] - g.yaw_origin[1];
  if (!(std::sqrt(dx * dx + dy * dy) > kMinYawRadius)) return previous;
  return std::atan2(dy, dx);
}

void axisFromApproach(float approach, float az, float out[3]) {
  const float c = std::cos(approach);
  out[0] = c * std::cos(az);
  out[1] = c * std::sin(az);
  out[2] = std::sin(approach);
}

}  // namespace

float angleBetween(const float a[3], const float b[3]) {
  float c[3];
  cross(a, b, c);
  return std::atan2(norm(c), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

float approachOf(const float axis[3], float az) {
  const float out = axis[0] * std::cos(az) + axis[1] * std::sin(az);
  return std::atan2(axis[2], out);
}

AxisHoldGeometry axisHoldGeometry(const ArmDescriptor& arm, const IkEngine& engine, uint8_t ik_mask) {
  AxisHoldGeometry g;
  if (!hasWrist(arm, engine)) return g;
  int active = 0;
  for (int i = 0; i < arm.joints; ++i)
    if (((ik_mask >> i) & 1u) && arm.joint[i].dh.type == JointType::Revolute) ++active;
  // A yaw joint first, about a vertical axis, and too few joints for the
  // whole axis: hold the approach angle. Anything else: the whole axis.
  JointArray home{};
  for (int i = 0; i < arm.joints; ++i) home[i] = arm.joint[i].home;
  Frame tool, frames[kMaxJoints];
  engine.forwardFrames(home, tool, frames);
  const bool vertical_first = arm.joints > 0 && arm.joint[0].dh.type == JointType::Revolute &&
                              (ik_mask & 1u) && std::fabs(frames[0].R[2][2]) > 0.9999f;
  if (active < int(kPoseTaskRows) && vertical_first) {
    g.kind = AxisHoldKind::kApproach;
    g.yaw_origin[0] = frames[0].p[0];
    g.yaw_origin[1] = frames[0].p[1];
  } else {
    g.kind = AxisHoldKind::kFree;
  }
  return g;
}

void captureAxis(AxisHoldState& h, const AxisHoldGeometry& g, const float tool_axis[3], const float target[3]) {
  for (int i = 0; i < 3; ++i) h.axis[i] = tool_axis[i];
  normalizeInPlace(h.axis);
  if (g.kind == AxisHoldKind::kApproach) {
    h.azimuth = azimuthOf(g, target, h.azimuth);
    h.approach = approachOf(h.axis, h.azimuth);
    axisFromApproach(h.approach, h.azimuth, h.axis);
  }
}

void steerAxis(AxisHoldState& h, const AxisHoldGeometry& g, const float target[3], const float tool_axis[3],
               float dpitch, float dyaw) {
  if (!std::isfinite(dpitch)) dpitch = 0.f;
  if (!std::isfinite(dyaw)) dyaw = 0.f;
  if (g.kind == AxisHoldKind::kApproach) {
    h.azimuth = azimuthOf(g, target, h.azimuth);
    if (dpitch != 0.f) {
      // Turning further away than the lead is not integrated (anti-windup).
      const float real = approachOf(tool_axis, h.azimuth);
      const float now = std::fabs(wrapPi(h.approach - real));
      const float next = wrapPi(h.approach + dpitch);
      const float ahead = std::fabs(wrapPi(next - real));
      if (!(ahead > kMaxLead && ahead > now)) h.approach = next;
    }
    axisFromApproach(h.approach, h.azimuth, h.axis);
    return;
  }
  if (g.kind != AxisHoldKind::kFree || (dpitch == 0.f && dyaw == 0.f)) return;
  float turned[3];
  // Pitch about the horizontal axis across the held one (tip up +); an
  // axis pointing straight up or down pitches about base y.
  const float up[3] = {0.f, 0.f, 1.f};
  float k[3];
  cross(h.axis, up, k);
  if (norm(k) < 1e-4f) {
    k[0] = 0.f;
    k[1] = h.axis[2] > 0.f ? 1.f : -1.f;
    k[2] = 0.f;
  }
  normalizeInPlace(k);
  rotate(h.axis, k, dpitch, turned);
  float yawed[3];
  rotate(turned, up, dyaw, yawed);
  normalizeInPlace(yawed);
  const float now = angleBetween(h.axis, tool_axis);
  const float ahead = angleBetween(yawed, tool_axis);
  if (ahead > kMaxLead && ahead > now) return;
  for (int i = 0; i < 3; ++i) h.axis[i] = yawed[i];
}

}  // namespace wiiarm
