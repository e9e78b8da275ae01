// From the generated arm data (ArmDescriptor, runtime joint count) to what the
// solver needs (Chain<N>, IkParams), plus a solver instance that picks the
// right compile-time N without touching the heap.
#pragma once

#include <new>

#include "wiiarm/arm_descriptor.h"
#include "wiiarm/ik_engine.h"
#include "wiiarm/wdls_solver.h"

namespace wiiarm {

template <int N>
Chain<N> chainOf(const ArmDescriptor& arm) {
  std::array<DhRow, N> rows{};
  for (int i = 0; i < N; ++i) rows[i] = arm.joint[i].dh;
  return makeChain<N>(rows, Vec3(arm.tool[0], arm.tool[1], arm.tool[2]), arm.tool_rpy, arm.base_xyz,
                      arm.base_rpy);
}

// The mechanical ranges of the arm file are the default (and widest) limits.
JointLimits mechanicalLimits(const ArmDescriptor& arm);

// Joints the IK moves: all but the wrist-rotate joint, which the operator
// turns with the d-pad and which moves neither the tool point nor the tool
// axis (it spins about that axis).
uint8_t ikActiveMask(const ArmDescriptor& arm);

// Length scale of the arm: every link length and offset of the DH table, the
// longest prismatic travel and the tool offset, summed (m). Lynx 6 0.44,
// Workpartner 0.8, Kesla 10.5.
float armReach(const ArmDescriptor& arm);

// Solver parameters from the arm file defaults for a control period dt (s):
// per-joint speed limits become per-step limits. Pose task: position rows
// weight 1, axis rows armReach/4 m/rad (on the Lynx 6, 1 deg of axis counts
// like 1.9 mm of tool point), and the axis clamp is the angle whose weighted
// error equals the position clamp (about 27 deg on the Lynx 6).
IkParams defaultIkParams(const ArmDescriptor& arm, float dt);

// Whether the arm has a wrist that points the tool: the last joint the IK
// moves is revolute and its axis lies across the tool axis, so turning it
// tilts the tool axis (Lynx 6: wrist; Workpartner: wrist_pitch). The Kesla
// crane has none (its last joint is the telescopic extension along the tool
// axis): the pose task still runs there and steers the jib direction, but a
// user interface should not offer it as tool orientation.
bool hasWrist(const ArmDescriptor& arm);
// The same with the arm's solver at hand (no second one built on the stack).
bool hasWrist(const ArmDescriptor& arm, const IkEngine& engine);

// Owns one WdlsSolver<N> for the arm's joint count in fixed storage.
class ArmSolver {
 public:
  explicit ArmSolver(const ArmDescriptor& arm);
  ~ArmSolver();
  ArmSolver(const ArmSolver&) = delete;
  ArmSolver& operator=(const ArmSolver&) = delete;

  IkEngine& engine() { return *engine_; }
  const IkEngine& engine() const { return *engine_; }
  const ArmDescriptor& arm() const { return *arm_; }

 private:
  alignas(WdlsSolver<kMaxJoints>) unsigned char storage_[sizeof(WdlsSolver<kMaxJoints>)];
  IkEngine* engine_;
  const ArmDescriptor* arm_;
};

}  // namespace wiiarm
