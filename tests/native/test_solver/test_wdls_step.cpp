// One WDLS step against the closed form in double, and the behaviour the
// solver must show over many steps: convergence, bounded steps at singularities,
// limits never left, moving away from a limit not penalised, the Lynx 6
// wrist rotate untouched, bad input rejected.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "solver_test_support.h"

using namespace wiiarm;
using namespace wiiarm::testing;

namespace {

constexpr float kDeg = 3.14159265358979f / 180.f;

IkParams paramsFor(const ArmDescriptor& a) {
  IkParams p = defaultIkParams(a, 0.01f);
  p.max_step.fill(0.f);          // most tests look at the bare WDLS step
  p.max_target_distance = 0.f;
  return p;
}

template <int N>
void checkClosedForm(const ArmDescriptor& a) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 300; ++trial) {
    WdlsSolver<N> solver(chainOf<N>(a));
    IkParams prm = paramsFor(a);
    prm.lambda = std::uniform_real_distribution<float>(0.01f, 1.0f)(rng);
    // Two steps so the second one has a weight history; compare the second.
    JointArray q = randomQ(a, rng, 0.05f);
    float p[3];
    solver.forward(q, p);
    std::normal_distribution<float> n(0.f, 0.02f * (a.joint[1].dh.a + 0.3f));
    float target[3] = {p[0] + n(rng), p[1] + n(rng), p[2] + n(rng)};
    solver.step(q, target, prm);

    const JointArray q_before = q;
    Eigen::Vector3d x;
    Eigen::Matrix<double, 3, N> J;
    referenceFk<N>(a, q_before, x, J);
    target[0] = float(x[0]) + n(rng);
    target[1] = float(x[1]) + n(rng);
    target[2] = float(x[2]) + n(rng);
    const StepReport rep = solver.step(q, target, prm);
    ASSERT_FALSE(rep.flags & kRejectedInput);

    Eigen::Matrix<double, N, 1> winv;
    for (int i = 0; i < N; ++i) winv[i] = solver.lastInverseWeights()[i];
    const Eigen::Vector3d dx = Eigen::Vector3d(target[0], target[1], target[2]) - x;
    const Eigen::Matrix<double, N, 1> dq_ref = referenceStep<N>(J, winv, dx, prm.lambda);
    for (int i = 0; i < N; ++i) {
      const double dq = double(q[i]) - double(q_before[i]);
      // Unless the final clamp acted on this joint, the step is the closed form.
      if (rep.limit_mask & (1u << i)) continue;
      EXPECT_NEAR(dq, dq_ref[i], 2e-5 + 1e-3 * std::abs(dq_ref[i])) << a.name << " joint " << i;
    }
  }
}

}  // namespace

TEST(WdlsStep, EqualsClosedFormInDouble) {
  for (const ArmDescriptor* a : kAllArms) {
    if (a->joints == 4) checkClosedForm<4>(*a);
    else if (a->joints == 5) checkClosedForm<5>(*a);
    else checkClosedForm<6>(*a);
  }
}

TEST(WdlsStep, InverseWeightsFollowChanDubey) {
  // Weights of the first step after reset: the gradient "grew" from 0, so
  // every limited joint gets w^-1 = 1 / (1 + |dH/dq|).
  const ArmDescriptor& a = arm("lynx6");
  WdlsSolver<5> solver(chainOf<5>(a));
  IkParams prm = paramsFor(a);
  JointArray q = homeQ(a);
  float p[3];
  solver.forward(q, p);
  float target[3] = {p[0] + 0.01f, p[1], p[2]};
  solver.step(q, target, prm);
  const JointArray home = homeQ(a);
  for (int i = 0; i < 4; ++i) {
    const float g = limitGradientMagnitude(home[i], a.joint[i].min, a.joint[i].max);
    EXPECT_NEAR(solver.lastInverseWeights()[i], 1.f / (1.f + g), 1e-6f) << i;
  }
  EXPECT_EQ(solver.lastInverseWeights()[4], 0.f) << "wrist rotate is not an IK joint";
}

TEST(WdlsStep, RepeatedStepsReachReachableTargets) {
  // Goals are FK of joint values up to ~35 deg (0.3 m prismatic) from home,
  // inside the limits: reachable, and the kind of distance an operator moves
  // the target. The target clamp is on, as in teleoperation.
  std::mt19937 rng(5);
  for (const ArmDescriptor* a : kAllArms) {
    ArmSolver s(*a);
    const bool crane = std::string(a->name) == "kesla2024";
    const float reach = crane ? 6.f : 0.5f;  // m, order of the arm's size
    int reached = 0;
    const int trials = 100;
    std::uniform_real_distribution<float> u(-0.6f, 0.6f);
    for (int t = 0; t < trials; ++t) {
      JointArray goal = homeQ(*a);
      for (int i = 0; i < a->joints; ++i) {
        const JointSpec& j = a->joint[i];
        goal[i] += u(rng) * (j.dh.type == JointType::Prismatic ? 0.5f : 1.f);
        if (j.limited) goal[i] = std::fmin(std::fmax(goal[i], j.min + 0.05f), j.max - 0.05f);
      }
      float target[3];
      s.engine().forward(goal, target);
      JointArray q = homeQ(*a);
      IkParams prm = paramsFor(*a);
      prm.max_target_distance = 0.05f * reach;
      s.engine().reset();
      for (int k = 0; k < 3000; ++k) s.engine().step(q, target, prm);
      float p[3];
      s.engine().forward(q, p);
      const float err = std::sqrt((p[0] - target[0]) * (p[0] - target[0]) +
                                  (p[1] - target[1]) * (p[1] - target[1]) +
                                  (p[2] - target[2]) * (p[2] - target[2]));
      if (err < 1e-3f * reach) ++reached;
    }
    // WDLS is local: a few goals lie behind a limit seen from home.
    EXPECT_GE(reached, trials * 95 / 100) << a->name;
  }
}

TEST(WdlsStep, StepIsBoundedAtAndNearSingularities) {
  // DLS: |dq| <= |dX| / (2 lambda) for any J, and W^-1 <= 1 keeps it so.
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = paramsFor(a);
  prm.limits.limited.fill(false);  // look at the bare singular geometry
  prm.lambda = 0.05f;
  struct Pose { const char* what; float q[5]; };
  const Pose poses[] = {
      // The tool points along z of the last frame, i.e. at right angles to the
      // links when q3 = 0; q3 = -90 deg puts it in line with the forearm.
      {"stretched up", {0, 90 * kDeg, 0, -90 * kDeg, 0}},
      {"stretched forward", {0, 0, 0, -90 * kDeg, 0}},
      {"nearly stretched", {0, 45 * kDeg, 0.1f * kDeg, -89.9f * kDeg, 0}},
      // cos(120) + cos(60) = 0 puts the wrist above the base; q3 = -60 points
      // the tool straight up: the tool point is on the waist axis.
      {"tool over the base", {0, 120 * kDeg, -60 * kDeg, -60 * kDeg, 0}},
      {"folded", {0, 90 * kDeg, -180 * kDeg, 0, 0}},
  };
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.f, 0.5f);
  for (const Pose& pose : poses) {
    for (int t = 0; t < 200; ++t) {
      JointArray q{};
      for (int i = 0; i < 5; ++i) q[i] = pose.q[i];
      const JointArray q0 = q;
      float target[3] = {n(rng), n(rng), n(rng)};  // anywhere, in or out of reach
      float p[3];
      s.engine().forward(q, p);
      const float dx = std::sqrt((target[0] - p[0]) * (target[0] - p[0]) +
                                 (target[1] - p[1]) * (target[1] - p[1]) +
                                 (target[2] - p[2]) * (target[2] - p[2]));
      s.engine().reset();
      s.engine().step(q, target, prm);
      float dq2 = 0;
      for (int i = 0; i < 5; ++i) dq2 += (q[i] - q0[i]) * (q[i] - q0[i]);
      EXPECT_LE(std::sqrt(dq2), dx / (2 * prm.lambda) * 1.001f) << pose.what;
    }
  }
}

TEST(WdlsStep, TenThousandRandomStepsNeverLeaveTheLimits) {
  std::mt19937 rng(11);
  for (const ArmDescriptor* a : kAllArms) {
    ArmSolver s(*a);
    IkParams prm = defaultIkParams(*a, 0.01f);
    JointArray q = homeQ(*a);
    std::normal_distribution<float> n(0.f, 3.f);
    std::uniform_real_distribution<float> lam(0.001f, 2.f);
    for (int k = 0; k < 10000; ++k) {
      prm.lambda = lam(rng);
      prm.max_target_distance = (k % 3 == 0) ? 0.f : 0.05f;
      float target[3] = {n(rng), n(rng), n(rng)};
      const StepReport rep = s.engine().step(q, target, prm);
      ASSERT_FALSE(rep.flags & kRejectedInput);
      for (int i = 0; i < a->joints; ++i) {
        ASSERT_TRUE(std::isfinite(q[i])) << a->name << " step " << k;
        if (!a->joint[i].limited) continue;
        ASSERT_GE(q[i], a->joint[i].min) << a->name << " joint " << i << " step " << k;
        ASSERT_LE(q[i], a->joint[i].max) << a->name << " joint " << i << " step " << k;
      }
    }
  }
}

TEST(WdlsStep, MovingAwayFromALimitIsNotPenalised) {
  const ArmDescriptor& a = arm("lynx6");
  WdlsSolver<5> solver(chainOf<5>(a));
  IkParams prm = paramsFor(a);
  // Elbow (joint 2) close to its upper limit.
  JointArray q = homeQ(a);
  q[2] = a.joint[2].max - 3 * kDeg;
  float p[3], J[15];
  // Step 1: push the elbow toward its limit (target along +column 2).
  solver.forward(q, p, J);
  float toward[3] = {p[0] + 0.01f * J[0 * 5 + 2], p[1] + 0.01f * J[1 * 5 + 2], p[2] + 0.01f * J[2 * 5 + 2]};
  solver.step(q, toward, prm);
  EXPECT_LT(solver.lastInverseWeights()[2], 0.5f) << "toward the limit: penalised";
  // Step 2 and on: pull it away; once the gradient falls the weight is 1.
  for (int k = 0; k < 3; ++k) {
    solver.forward(q, p, J);
    float away[3] = {p[0] - 0.01f * J[0 * 5 + 2], p[1] - 0.01f * J[1 * 5 + 2], p[2] - 0.01f * J[2 * 5 + 2]};
    solver.step(q, away, prm);
  }
  EXPECT_FLOAT_EQ(solver.lastInverseWeights()[2], 1.f) << "away from the limit: not penalised";
}

TEST(WdlsStep, ArmWithoutLimitsKeepsUnitWeights) {
  const ArmDescriptor& a = arm("workpartner");
  WdlsSolver<5> solver(chainOf<5>(a));
  IkParams prm = paramsFor(a);
  std::mt19937 rng(8);
  JointArray q = homeQ(a);
  for (int k = 0; k < 100; ++k) {
    float target[3] = {0.5f, 0.1f * std::sin(k * 0.1f), 0.2f};
    solver.step(q, target, prm);
    for (int i = 0; i < 5; ++i) {
      if (!((prm.active_mask >> i) & 1u)) continue;
      EXPECT_EQ(solver.lastInverseWeights()[i], 1.f);
    }
  }
}

TEST(WdlsStep, Lynx6WristRotateNeverMovesInPositionIk) {
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = defaultIkParams(a, 0.01f);
  std::mt19937 rng(4);
  std::normal_distribution<float> n(0.f, 0.3f);
  JointArray q = homeQ(a);
  const float wrist = q[4];
  for (int k = 0; k < 5000; ++k) {
    float target[3] = {n(rng), n(rng), n(rng)};
    s.engine().step(q, target, prm);
    ASSERT_EQ(q[4], wrist);
  }
}

TEST(WdlsStep, TargetIsClampedToMaximumDistance) {
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = paramsFor(a);
  prm.max_target_distance = 0.02f;
  JointArray q = homeQ(a);
  float p[3];
  s.engine().forward(q, p);
  float far[3] = {p[0] + 1.f, p[1], p[2]};
  const StepReport rep = s.engine().step(q, far, prm);
  EXPECT_TRUE(rep.flags & kTargetClamped);
  EXPECT_NEAR(rep.error, 0.02f, 1e-6f);
  float near[3] = {p[0] + 0.001f, p[1], p[2]};
  EXPECT_FALSE(s.engine().step(q, near, prm).flags & kTargetClamped);
}

TEST(WdlsStep, StepLimitKeepsDirection) {
  const ArmDescriptor& a = arm("lynx6");
  WdlsSolver<5> free_solver(chainOf<5>(a)), limited_solver(chainOf<5>(a));
  IkParams prm = paramsFor(a);
  JointArray q1 = homeQ(a), q2 = homeQ(a);
  float p[3];
  free_solver.forward(q1, p);
  float target[3] = {p[0] + 0.05f, p[1] + 0.03f, p[2] - 0.02f};
  free_solver.step(q1, target, prm);
  prm.max_step.fill(0.001f);
  const StepReport rep = limited_solver.step(q2, target, prm);
  EXPECT_TRUE(rep.flags & kStepLimited);
  const JointArray h = homeQ(a);
  float max_ratio = 0.f;
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(std::fabs(q2[i] - h[i]), 0.001f + 1e-6f);
    max_ratio = std::fmax(max_ratio, std::fabs(q2[i] - h[i]) / 0.001f);
  }
  EXPECT_NEAR(max_ratio, 1.f, 1e-3f);
  // Same direction: the limited step is a positive multiple of the free one.
  const float k = (q2[1] - h[1]) / (q1[1] - h[1]);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(q2[i] - h[i], k * (q1[i] - h[i]), 1e-5f);
}

TEST(WdlsStep, NonFiniteInputIsRejectedAndChangesNothing) {
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = paramsFor(a);
  const float nan = std::nanf(""), inf = INFINITY;
  JointArray q = homeQ(a);
  const JointArray q0 = q;
  float p[3];
  s.engine().forward(q, p);

  const float bad_targets[][3] = {{nan, p[1], p[2]}, {p[0], inf, p[2]}, {p[0], p[1], -inf}};
  for (const auto& t : bad_targets) {
    EXPECT_TRUE(s.engine().step(q, t, prm).flags & kRejectedInput);
    EXPECT_EQ(q, q0);
  }
  JointArray q_nan = q;
  q_nan[1] = nan;
  const JointArray q_nan0 = q_nan;
  EXPECT_TRUE(s.engine().step(q_nan, p, prm).flags & kRejectedInput);
  EXPECT_EQ(std::memcmp(&q_nan, &q_nan0, sizeof q_nan), 0);

  for (float lam : {0.f, -0.1f, nan, inf}) {
    IkParams bad = prm;
    bad.lambda = lam;
    EXPECT_TRUE(s.engine().step(q, p, bad).flags & kRejectedInput) << lam;
    EXPECT_EQ(q, q0);
  }
  IkParams inverted = prm;
  inverted.limits.min[1] = inverted.limits.max[1];
  EXPECT_TRUE(s.engine().step(q, p, inverted).flags & kRejectedInput);
  EXPECT_EQ(q, q0);
}

TEST(WdlsStep, AdaptiveDampingRaisesLambdaOnlyNearSingularities) {
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = paramsFor(a);
  prm.limits.limited.fill(false);
  prm.lambda = 0.01f;
  prm.lambda_max = 0.1f;
  prm.sigma_threshold = 0.03f;
  JointArray stretched{};
  stretched[1] = 90 * kDeg;
  stretched[3] = -90 * kDeg;  // links and tool in one vertical line
  float p[3];
  s.engine().forward(stretched, p);
  float t[3] = {p[0], p[1], p[2] + 0.05f};  // further up: unreachable, singular direction
  StepReport rep = s.engine().step(stretched, t, prm);
  EXPECT_TRUE(rep.flags & kDampingRaised);
  EXPECT_GT(rep.lambda_used, 0.05f);

  JointArray comfy = homeQ(a);
  s.engine().forward(comfy, p);
  float t2[3] = {p[0] + 0.01f, p[1], p[2]};
  rep = s.engine().step(comfy, t2, prm);
  EXPECT_FALSE(rep.flags & kDampingRaised);
  EXPECT_FLOAT_EQ(rep.lambda_used, 0.01f);
}
