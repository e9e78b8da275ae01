// The solver as the layers above it see it: joint count known at run time,
// arrays of kMaxJoints, no Eigen in the interface. One virtual call per control
// tick is the price of picking the arm at run time (twin, tools, settings).
#pragma once

#include <array>
#include <cstdint>

#include "wiiarm/joint_types.h"

namespace wiiarm {

struct JointLimits {
  JointArray min{};
  JointArray max{};
  std::array<bool, kMaxJoints> limited{};  // false: no limit, weight stays 1
};

struct IkParams {
  float lambda = 0.1f;               // damping, metres (task units)
  float lambda_max = 0.f;            // extra adaptive damping near singularities; 0 = off
  float sigma_threshold = 0.02f;     // smallest singular value below which it acts
  float max_target_distance = 0.f;   // clamp of |target - end effector|, m; <= 0: none
  JointArray max_step{};             // per joint |dq| per step (rad or m); 0 = unlimited
  JointLimits limits{};
  uint8_t active_mask = 0xff;        // joints the position IK may move (bit i = joint i)
};

enum StepFlag : uint16_t {
  kTargetClamped = 1u << 0,   // target was farther than max_target_distance
  kAtLimit = 1u << 1,         // some joint ends the step on a limit
  kStepLimited = 1u << 2,     // dq was scaled down to respect max_step
  kRejectedInput = 1u << 3,   // q, target or params not finite / invalid: nothing changed
  kDampingRaised = 1u << 4,   // adaptive damping was active
};

struct StepReport {
  uint16_t flags = 0;
  uint8_t limit_mask = 0;     // bit i: joint i sits on a limit after the step
  float lambda_used = 0.f;
  float error = 0.f;          // |target - p(q)| before the step (after the clamp), m
};

// What a solver remembers between steps: the Chan-Dubey weights compare each
// joint's limit gradient with the previous step's. A state snapshot carries
// it, so a replay started mid-session continues bit for bit.
struct SolverHistory {
  JointArray prev_grad{};  // |dH/dq| of the last accepted step, per joint
  JointArray last_winv{};  // W^-1 of that step (diagnostics)
};

class IkEngine {
 public:
  virtual ~IkEngine() = default;
  virtual int joints() const = 0;
  // p = end effector for q; jac (optional) is 3 x joints(), row-major.
  virtual void forward(const JointArray& q, float p[3], float* jac = nullptr) const = 0;
  // One WDLS control step; q is updated in place unless the input is rejected.
  virtual StepReport step(JointArray& q, const float target[3], const IkParams& params) = 0;
  // Forget the weight history (after a jump of q: home pose, re-center, load).
  virtual void reset() = 0;
  // The weight history, and putting one back (entries past joints() are 0 / ignored).
  virtual SolverHistory history() const = 0;
  virtual void setHistory(const SolverHistory& h) = 0;
};

}  // namespace wiiarm
