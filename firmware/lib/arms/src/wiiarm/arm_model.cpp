#include "wiiarm/arm_model.h"

#include <cmath>
#include <cstdlib>

#include "wiiarm/generated/all_arms.h"

namespace wiiarm {

JointLimits mechanicalLimits(const ArmDescriptor& arm) {
  JointLimits lim{};
  for (int i = 0; i < arm.joints; ++i) {
    lim.limited[i] = arm.joint[i].limited;
    lim.min[i] = arm.joint[i].min;
    lim.max[i] = arm.joint[i].max;
  }
  return lim;
}

uint8_t ikActiveMask(const ArmDescriptor& arm) {
  uint8_t mask = static_cast<uint8_t>((1u << arm.joints) - 1u);
  if (arm.defaults.wrist_rotate >= 0) mask &= static_cast<uint8_t>(~(1u << arm.defaults.wrist_rotate));
  return mask;
}

float armReach(const ArmDescriptor& arm) {
  float reach = std::sqrt(arm.tool[0] * arm.tool[0] + arm.tool[1] * arm.tool[1] + arm.tool[2] * arm.tool[2]);
  for (int i = 0; i < arm.joints; ++i) {
    const JointSpec& j = arm.joint[i];
    reach += std::fabs(j.dh.a) + std::fabs(j.dh.d);
    if (j.dh.type == JointType::Prismatic && j.limited)
      reach += std::fmax(std::fabs(j.min), std::fabs(j.max));
  }
  return reach;
}

IkParams defaultIkParams(const ArmDescriptor& arm, float dt) {
  IkParams p{};
  p.lambda = arm.defaults.lambda;
  p.max_target_distance = arm.defaults.max_target_distance;
  p.limits = mechanicalLimits(arm);
  p.active_mask = ikActiveMask(arm);
  for (int i = 0; i < arm.joints; ++i) p.max_step[i] = arm.joint[i].max_speed * dt;
  const float axis_weight = 0.25f * armReach(arm);
  p.task_weight = {1.f, 1.f, 1.f, axis_weight, axis_weight};
  if (p.max_target_distance > 0.f && axis_weight > 0.f)
    p.max_axis_angle = std::asin(std::fmin(1.f, p.max_target_distance / axis_weight));
  return p;
}

bool hasWrist(const ArmDescriptor& arm) {
  ArmSolver solver(arm);
  return hasWrist(arm, solver.engine());
}

bool hasWrist(const ArmDescriptor& arm, const IkEngine& engine) {
  const uint8_t mask = ikActiveMask(arm);
  int last = -1;
  for (int i = 0; i < arm.joints; ++i)
    if ((mask >> i) & 1u) last = i;
  if (last < 0 || arm.joint[last].dh.type != JointType::Revolute || engine.joints() != arm.joints) return false;
  JointArray home{};
  for (int i = 0; i < arm.joints; ++i) home[i] = arm.joint[i].home;
  Frame tool, frames[kMaxJoints];
  engine.forwardFrames(home, tool, frames);
  // |z_last x z_tool|^2 = sin^2 of the angle between the two axes. It is set
  // by the DH twists after the joint, so the pose (home) does not matter.
  const float zl[3] = {frames[last].R[0][2], frames[last].R[1][2], frames[last].R[2][2]};
  const float zt[3] = {tool.R[0][2], tool.R[1][2], tool.R[2][2]};
  const float c[3] = {zl[1] * zt[2] - zl[2] * zt[1], zl[2] * zt[0] - zl[0] * zt[2],
                      zl[0] * zt[1] - zl[1] * zt[0]};
  const float cross2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
  return cross2 > 0.25f;  // more than 30 deg apart
}

namespace {

#if defined(ESP_PLATFORM)
// The device only ever runs the arms compiled into it (the registry), so it
// carries the solver only for their joint counts: each WdlsSolver<N> with
// both tasks is ~18 kB of Xtensa code, and instantiating N = 1..6 for three
// arms that have 4 and 5 joints would waste most of it.
constexpr bool compiledArmHas(int n) {
  for (const ArmDescriptor* a : kAllArms)
    if (a->joints == n) return true;
  return false;
}
#else
// Host builds (tests, twin, Python extension) take any arm description.
constexpr bool compiledArmHas(int) { return true; }
#endif

template <int N>
IkEngine* construct(void* storage, const ArmDescriptor& arm) {
  static_assert(sizeof(WdlsSolver<N>) <= sizeof(WdlsSolver<kMaxJoints>), "storage too small");
  if constexpr (compiledArmHas(N)) {
    return new (storage) WdlsSolver<N>(chainOf<N>(arm));
  } else {
    return nullptr;
  }
}

}  // namespace

ArmSolver::ArmSolver(const ArmDescriptor& arm) : engine_(nullptr), arm_(&arm) {
  switch (arm.joints) {
    case 1: engine_ = construct<1>(storage_, arm); break;
    case 2: engine_ = construct<2>(storage_, arm); break;
    case 3: engine_ = construct<3>(storage_, arm); break;
    case 4: engine_ = construct<4>(storage_, arm); break;
    case 5: engine_ = construct<5>(storage_, arm); break;
    default: engine_ = construct<6>(storage_, arm); break;  // the generator refuses > 6
  }
  // Only on the device, only for an arm that is not in its registry -- which
  // the application never builds (every arm it uses comes from findArm).
  // Stopping is the one safe answer: no solver means no servo command.
  if (engine_ == nullptr) std::abort();
}

ArmSolver::~ArmSolver() { engine_->~IkEngine(); }

}  // namespace wiiarm
