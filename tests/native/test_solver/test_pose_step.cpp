// The 5-D pose task (tool point + tool z axis): one step against its
// definition built from finite differences, poses reached from home, long
// random sessions that never leave the limits or produce NaN, the axis clamp
// and its degenerate cases, task weights, singular wrist poses, and the
// Kesla crane, which has no wrist.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "solver_test_support.h"

using namespace wiiarm;
using namespace wiiarm::testing;

namespace {

constexpr float kDeg = 3.14159265358979f / 180.f;

IkParams bare(const ArmDescriptor& a) {
  IkParams p = defaultIkParams(a, 0.01f);
  p.max_step.fill(0.f);
  return p;
}

double norm3(const float a[3], const float b[3]) {
  double s = 0;
  for (int k = 0; k < 3; ++k) s += (double(a[k]) - b[k]) * (double(a[k]) - b[k]);
  return std::sqrt(s);
}

// A goal the arm can reach: FK of joint values up to ~35 deg (0.3 m
// prismatic) from home, inside the limits.
JointArray reachableGoal(const ArmDescriptor& a, std::mt19937& rng, float spread = 0.6f) {
  std::uniform_real_distribution<float> u(-spread, spread);
  JointArray goal = homeQ(a);
  for (int i = 0; i < a.joints; ++i) {
    const JointSpec& j = a.joint[i];
    goal[i] += u(rng) * (j.dh.type == JointType::Prismatic ? 0.5f : 1.f);
    if (j.limited) goal[i] = std::fmin(std::fmax(goal[i], j.min + 0.05f), j.max - 0.05f);
  }
  return goal;
}

template <int N>
void checkAgainstFiniteDifferences(const ArmDescriptor& a) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> u01(0.f, 1.f);
  for (int trial = 0; trial < 300; ++trial) {
    WdlsSolver<N> solver(chainOf<N>(a));
    IkParams prm = bare(a);
    prm.max_target_distance = 0.f;
    prm.max_axis_angle = 0.f;  // saturation at 90 deg only
    prm.lambda = 0.01f + u01(rng);
    for (int r = 0; r < 5; ++r) prm.task_weight[r] = 0.05f + 2.f * u01(rng);
    // Two steps so the second has a weight history; compare the second.
    JointArray q = randomQ(a, rng, 0.05f);
    const bool crane = std::string(a.name) == "kesla2024";
    std::normal_distribution<float> n(0.f, crane ? 0.2f : 0.02f), tilt(0.f, 0.3f);
    for (int s = 0; s < 2; ++s) {
      const JointArray q_before = q;
      float p[3], z[3];
      toolPointAndAxis(solver, q, p, z);
      float target[3] = {p[0] + n(rng), p[1] + n(rng), p[2] + n(rng)};
      // An axis within 60 deg of the tool's: below the 90 deg saturation.
      float axis[3] = {z[0] + tilt(rng), z[1] + tilt(rng), z[2] + tilt(rng)};
      if (angleBetween(axis, z) > 60 * kDeg) axis[0] = z[0], axis[1] = z[1], axis[2] = z[2];
      const StepReport rep = solver.stepPose(q, target, axis, prm);
      ASSERT_FALSE(rep.flags & kRejectedInput);
      ASSERT_FALSE(rep.flags & (kAxisClamped | kTargetClamped));
      if (s == 0) continue;
      VecN<N, double> winv;
      for (int i = 0; i < N; ++i) winv[i] = solver.lastInverseWeights()[i];
      const VecN<N, double> dq_ref =
          referencePoseStep<N>(a, q_before, target, axis, winv, prm.task_weight, prm.lambda);
      // float against double: the step's own conditioning (up to ~(sigma_max /
      // lambda)^2) costs up to ~3e-3 of its size on the Kesla, measured over
      // 20000 random cases; a wrong sign or weight costs all of it.
      const double tol = 5e-5 + 5e-3 * dq_ref.cwiseAbs().maxCoeff();
      for (int i = 0; i < N; ++i) {
        if (rep.limit_mask & (1u << i)) continue;  // the final clamp acted there
        const double dq = double(q[i]) - double(q_before[i]);
        EXPECT_NEAR(dq, dq_ref[i], tol) << a.name << " joint " << i;
      }
    }
  }
}

}  // namespace

TEST(PoseStep, EqualsItsDefinitionWithFiniteDifferenceJacobian) {
  for (const ArmDescriptor* a : kAllArms) {
    if (a->joints == 4) checkAgainstFiniteDifferences<4>(*a);
    else if (a->joints == 5) checkAgainstFiniteDifferences<5>(*a);
    else checkAgainstFiniteDifferences<6>(*a);
  }
}

TEST(PoseStep, ReachesReachablePosesWithin1mmAnd1Degree) {
  // The brief's measure: Lynx 6 and Workpartner from home, each goal a pose
  // (point + axis) of random joint values. Default parameters, as the
  // teleop uses them (target and axis clamps on), without speed limits.
  std::mt19937 rng(77);
  for (const char* name : {"lynx6", "workpartner"}) {
    const ArmDescriptor& a = arm(name);
    ArmSolver s(a);
    const int trials = 100;
    int reached = 0;
    double worst_mm = 0, worst_deg = 0;
    for (int t = 0; t < trials; ++t) {
      const JointArray goal = reachableGoal(a, rng);
      float gp[3], gz[3];
      toolPointAndAxis(s.engine(), goal, gp, gz);
      JointArray q = homeQ(a);
      IkParams prm = bare(a);
      s.engine().reset();
      for (int k = 0; k < 2000; ++k) s.engine().stepPose(q, gp, gz, prm);
      float p[3], z[3];
      toolPointAndAxis(s.engine(), q, p, z);
      const double mm = 1e3 * norm3(p, gp), deg = angleBetween(z, gz) / kDeg;
      if (mm < 1.0 && deg < 1.0) ++reached;
      else worst_mm = std::fmax(worst_mm, mm), worst_deg = std::fmax(worst_deg, deg);
    }
    EXPECT_GE(reached, trials * 95 / 100) << name << ": worst miss " << worst_mm << " mm, " << worst_deg << " deg";
    std::printf("%s: %d of %d poses within 1 mm and 1 deg\n", name, reached, trials);
  }
}

TEST(PoseStep, KeslaCraneHasNoWristButThePoseTaskStillReachesTheJibDirection) {
  // No wrist: the "tool axis" is the jib (the extension's axis); the pose
  // task steers it through the boom/jib/extension redundancy.
  EXPECT_TRUE(hasWrist(arm("lynx6")));
  EXPECT_TRUE(hasWrist(arm("workpartner")));
  EXPECT_FALSE(hasWrist(arm("kesla2024")));
  const ArmDescriptor& a = arm("kesla2024");
  ArmSolver s(a);
  std::mt19937 rng(12);
  int reached = 0;
  const int trials = 50;
  for (int t = 0; t < trials; ++t) {
    const JointArray goal = reachableGoal(a, rng, 0.4f);
    float gp[3], gz[3];
    toolPointAndAxis(s.engine(), goal, gp, gz);
    JointArray q = homeQ(a);
    IkParams prm = bare(a);
    s.engine().reset();
    for (int k = 0; k < 3000; ++k) ASSERT_FALSE(s.engine().stepPose(q, gp, gz, prm).flags & kRejectedInput);
    float p[3], z[3];
    toolPointAndAxis(s.engine(), q, p, z);
    if (norm3(p, gp) < 1e-3 && angleBetween(z, gz) < 1 * kDeg) ++reached;
  }
  EXPECT_GE(reached, trials * 9 / 10);
}

TEST(PoseStep, RandomLongSessionsNeverLeaveTheLimitsOrProduceNaN) {
  // Random targets and axes in and out of reach (and opposite the tool),
  // random lambda, weights, clamps, step limits and adaptive damping,
  // position and pose steps interleaved on one engine.
  std::mt19937 rng(31);
  for (const ArmDescriptor* a : kAllArms) {
    ArmSolver s(*a);
    const float scale = std::string(a->name) == "kesla2024" ? 8.f : 0.5f;
    std::normal_distribution<float> n(0.f, scale), unit(0.f, 1.f);
    std::uniform_real_distribution<float> u01(0.f, 1.f);
    JointArray q = homeQ(*a);
    for (int k = 0; k < 20000; ++k) {
      IkParams prm = defaultIkParams(*a, 0.01f);
      if (k % 500 == 0) {
        for (int i = 0; i < a->joints; ++i) prm.max_step[i] = (k / 500) % 3 ? 0.f : 0.02f;
      }
      prm.lambda = 0.001f + 2.f * u01(rng);
      prm.lambda_max = k % 7 == 0 ? 0.2f : 0.f;
      prm.max_target_distance = k % 3 == 0 ? 0.f : 0.05f * scale;
      prm.max_axis_angle = k % 4 == 0 ? 0.f : 1.2f * u01(rng);
      for (int r = 0; r < 5; ++r) prm.task_weight[r] = k % 11 == 0 ? 0.f : 2.f * u01(rng);
      float target[3] = {n(rng), n(rng), n(rng)};
      float axis[3] = {unit(rng), unit(rng), unit(rng)};
      if (k % 13 == 0) {  // exactly opposite the tool axis
        float p[3], z[3];
        toolPointAndAxis(s.engine(), q, p, z);
        axis[0] = -z[0], axis[1] = -z[1], axis[2] = -z[2];
      }
      const StepReport rep = k % 5 == 0 ? s.engine().step(q, target, prm) : s.engine().stepPose(q, target, axis, prm);
      ASSERT_FALSE(rep.flags & kRejectedInput) << a->name << " step " << k;
      ASSERT_TRUE(std::isfinite(rep.error) && std::isfinite(rep.axis_error) && std::isfinite(rep.lambda_used));
      for (int i = 0; i < a->joints; ++i) {
        ASSERT_TRUE(std::isfinite(q[i])) << a->name << " step " << k;
        if (!a->joint[i].limited) continue;
        ASSERT_GE(q[i], a->joint[i].min) << a->name << " joint " << i << " step " << k;
        ASSERT_LE(q[i], a->joint[i].max) << a->name << " joint " << i << " step " << k;
      }
    }
  }
}

TEST(PoseStep, AxisIsNormalisedAndAZeroOrNonFiniteAxisIsRejected) {
  const ArmDescriptor& a = arm("lynx6");
  IkParams prm = bare(a);
  float p[3], z[3];
  WdlsSolver<5> ref(chainOf<5>(a));
  JointArray q_ref = homeQ(a);
  toolPointAndAxis(ref, q_ref, p, z);
  const float target[3] = {p[0] + 0.01f, p[1] - 0.01f, p[2]};
  const float unit[3] = {0.6f, 0.f, -0.8f};
  ref.stepPose(q_ref, target, unit, prm);
  for (float k : {1e-30f, 0.5f, 7.f, 3e38f}) {
    WdlsSolver<5> s(chainOf<5>(a));
    JointArray q = homeQ(a);
    const float scaled[3] = {unit[0] * k, unit[1] * k, unit[2] * k};
    ASSERT_FALSE(s.stepPose(q, target, scaled, prm).flags & kRejectedInput) << k;
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(q[i], q_ref[i], 1e-6f) << "axis scaled by " << k;
  }
  const float nan = std::nanf(""), inf = INFINITY;
  const float bad[][3] = {{0, 0, 0}, {nan, 0, 1}, {0, inf, 1}, {-0.f, 0.f, -0.f}};
  for (const auto& axis : bad) {
    WdlsSolver<5> s(chainOf<5>(a));
    JointArray q = homeQ(a);
    const JointArray q0 = q;
    EXPECT_TRUE(s.stepPose(q, target, axis, prm).flags & kRejectedInput);
    EXPECT_EQ(q, q0);
  }
  // Pose parameters are checked too: a negative or NaN weight, a NaN clamp.
  for (int which = 0; which < 3; ++which) {
    IkParams badp = prm;
    if (which == 0) badp.task_weight[3] = -1.f;
    if (which == 1) badp.task_weight[0] = nan;
    if (which == 2) badp.max_axis_angle = nan;
    WdlsSolver<5> s(chainOf<5>(a));
    JointArray q = homeQ(a);
    const JointArray q0 = q;
    EXPECT_TRUE(s.stepPose(q, target, unit, badp).flags & kRejectedInput) << which;
    EXPECT_EQ(q, q0);
  }
}

TEST(PoseStep, AxisBeyondTheClampAngleStepsAsIfItWereAtTheClampAngle) {
  // theta > theta_c: the error keeps its direction and gets the length it has
  // at theta_c. So the step toward an axis 80 deg away equals the step toward
  // the axis 20 deg away on the same great circle.
  const ArmDescriptor& a = arm("workpartner");
  std::mt19937 rng(5);
  for (int t = 0; t < 50; ++t) {
    const JointArray q0 = randomQ(a, rng);
    WdlsSolver<5> s1(chainOf<5>(a)), s2(chainOf<5>(a));
    float p[3], z[3];
    toolPointAndAxis(s1, q0, p, z);
    IkParams prm = bare(a);
    prm.max_axis_angle = 20 * kDeg;
    // A unit vector across z, then axes at 80 and 20 deg from z along it.
    Eigen::Vector3f zv(z[0], z[1], z[2]), u = zv.unitOrthogonal();
    u = Eigen::AngleAxisf(float(t), zv) * u;
    const Eigen::Vector3f far = std::cos(80 * kDeg) * zv + std::sin(80 * kDeg) * u;
    const Eigen::Vector3f at = std::cos(20 * kDeg) * zv + std::sin(20 * kDeg) * u;
    JointArray q1 = q0, q2 = q0;
    const StepReport r1 = s1.stepPose(q1, p, far.data(), prm);
    const StepReport r2 = s2.stepPose(q2, p, at.data(), prm);
    EXPECT_TRUE(r1.flags & kAxisClamped);
    // (r2 sits on the clamp angle: either flag is right within rounding.)
    JointArray q3 = q0;
    const Eigen::Vector3f inside = std::cos(10 * kDeg) * zv + std::sin(10 * kDeg) * u;
    EXPECT_FALSE(WdlsSolver<5>(chainOf<5>(a)).stepPose(q3, p, inside.data(), prm).flags & kAxisClamped);
    EXPECT_NEAR(r1.axis_error, 80 * kDeg, 1e-4f);
    EXPECT_NEAR(r2.axis_error, 20 * kDeg, 1e-4f);
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(q1[i], q2[i], 2e-5f) << "joint " << i;
  }
}

TEST(PoseStep, OppositeAxisStillTurnsTheTool) {
  // a = -z: z x a has no direction. The step must still turn the axis (about
  // the tool row the arm turns best), flag it, and converge from there.
  for (const char* name : {"lynx6", "workpartner"}) {
    const ArmDescriptor& a = arm(name);
    ArmSolver s(a);
    JointArray q = homeQ(a);
    float p[3], z[3];
    toolPointAndAxis(s.engine(), q, p, z);
    const float axis[3] = {-z[0], -z[1], -z[2]};
    IkParams prm = bare(a);
    prm.task_weight[kRowX] = prm.task_weight[kRowY] = prm.task_weight[kRowZ] = 0.f;  // axis only
    prm.limits.limited.fill(false);
    const StepReport rep = s.engine().stepPose(q, p, axis, prm);
    EXPECT_TRUE(rep.flags & kAxisOpposite) << name;
    EXPECT_NEAR(rep.axis_error, 3.14159265f, 1e-3f);
    float p1[3], z1[3];
    toolPointAndAxis(s.engine(), q, p1, z1);
    EXPECT_LT(angleBetween(z1, axis), 179.f * kDeg) << name << ": the axis did not move";
    for (int k = 0; k < 1000; ++k) s.engine().stepPose(q, p, axis, prm);
    toolPointAndAxis(s.engine(), q, p1, z1);
    EXPECT_LT(angleBetween(z1, axis), 0.1f * kDeg) << name;
  }
}

TEST(PoseStep, ZeroAxisWeightsGiveThePositionStep) {
  // With the axis rows weighted 0 the 5-D task is the 3-D task.
  std::mt19937 rng(17);
  for (const ArmDescriptor* a : kAllArms) {
    ArmSolver s3(*a), s5(*a);
    for (int t = 0; t < 100; ++t) {
      JointArray q3 = randomQ(*a, rng), q5 = q3;
      float p[3];
      s3.engine().forward(q3, p);
      const float target[3] = {p[0] + 0.03f, p[1] - 0.02f, p[2] + 0.01f};
      const float axis[3] = {0.3f, -0.2f, 0.9f};
      IkParams prm = bare(*a);
      prm.task_weight[kRowTiltX] = prm.task_weight[kRowTiltY] = 0.f;
      s3.engine().step(q3, target, prm);
      s5.engine().stepPose(q5, target, axis, prm);
      for (int i = 0; i < a->joints; ++i) EXPECT_NEAR(q5[i], q3[i], 1e-5f) << a->name << " joint " << i;
    }
  }
}

TEST(PoseStep, StepIsBoundedAtSingularWristPosesForAxisPlusAndMinusZ) {
  // DLS: |dq| <= |e| / (2 lambda) with e the weighted, clamped task error,
  // for any J (W^-1 <= 1 keeps it so). Poses where the position or the axis
  // rows lose rank: the tool straight up over the base (waist moves
  // neither), stretched, folded; the axis asked along +z and -z.
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = bare(a);
  prm.limits.limited.fill(false);
  prm.lambda = 0.05f;
  const float poses[][5] = {
      {0, 120 * kDeg, -60 * kDeg, -60 * kDeg, 0},   // tool point on the waist axis, tool up
      {0, 90 * kDeg, 0, -90 * kDeg, 0},             // stretched up, tool up
      {0, 90 * kDeg, 0, 90 * kDeg, 0},              // stretched up, tool down
      {0, 0, 0, -90 * kDeg, 0},                     // stretched forward
      {0, 90 * kDeg, -180 * kDeg, 0, 0},            // folded
  };
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.f, 0.3f);
  for (const auto& pose : poses) {
    for (float sign : {1.f, -1.f}) {
      for (int t = 0; t < 100; ++t) {
        JointArray q{};
        for (int i = 0; i < 5; ++i) q[i] = pose[i];
        const JointArray q0 = q;
        const float axis[3] = {0, 0, sign};
        float target[3] = {n(rng), n(rng), n(rng)};
        if (t == 0) s.engine().forward(q, target);  // also: position already there
        s.engine().reset();
        const StepReport rep = s.engine().stepPose(q, target, axis, prm);
        ASSERT_FALSE(rep.flags & kRejectedInput);
        const float wp = prm.task_weight[kRowX], wo = prm.task_weight[kRowTiltX];
        const float so = std::sin(std::fmin(rep.axis_error, std::fmin(prm.max_axis_angle, 1.5707964f)));
        const float e = std::sqrt(wp * wp * rep.error * rep.error + wo * wo * so * so);
        float dq2 = 0;
        for (int i = 0; i < 5; ++i) {
          ASSERT_TRUE(std::isfinite(q[i]));
          dq2 += (q[i] - q0[i]) * (q[i] - q0[i]);
        }
        EXPECT_LE(std::sqrt(dq2), e / (2 * prm.lambda) * 1.001f + 1e-6f);
      }
    }
  }
}

TEST(PoseStep, WristRotateNeverMovesAndStepLimitsKeepTheDirection) {
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = defaultIkParams(a, 0.01f);
  std::mt19937 rng(4);
  std::normal_distribution<float> n(0.f, 0.3f);
  JointArray q = homeQ(a);
  const float wrist = q[4];
  for (int k = 0; k < 5000; ++k) {
    const float target[3] = {n(rng), n(rng), n(rng)}, axis[3] = {n(rng), n(rng), n(rng)};
    const JointArray before = q;
    s.engine().stepPose(q, target, axis, prm);
    ASSERT_EQ(q[4], wrist);
    for (int i = 0; i < 5; ++i) ASSERT_LE(std::fabs(q[i] - before[i]), prm.max_step[i] * 1.0001f);
  }
  // Same step with and without a step limit: a positive multiple.
  WdlsSolver<5> free_s(chainOf<5>(a)), lim_s(chainOf<5>(a));
  IkParams fp = bare(a), lp = bare(a);
  lp.max_step.fill(0.001f);
  JointArray q1 = homeQ(a), q2 = homeQ(a);
  float p[3], z[3];
  toolPointAndAxis(free_s, q1, p, z);
  const float target[3] = {p[0] + 0.03f, p[1] + 0.02f, p[2] - 0.02f}, axis[3] = {z[0], z[1], z[2] - 0.3f};
  free_s.stepPose(q1, target, axis, fp);
  EXPECT_TRUE(lim_s.stepPose(q2, target, axis, lp).flags & kStepLimited);
  const JointArray h = homeQ(a);
  const float k = (q2[1] - h[1]) / (q1[1] - h[1]);
  EXPECT_GT(k, 0.f);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(q2[i] - h[i], k * (q1[i] - h[i]), 1e-5f) << i;
}

TEST(PoseStep, AdaptiveDampingIgnoresTheStructuralRankDeficit) {
  // 5 rows, 4 IK joints on the Lynx 6: one singular value is always 0. That
  // is not a singularity; damping must be raised only at a real one.
  const ArmDescriptor& a = arm("lynx6");
  ArmSolver s(a);
  IkParams prm = bare(a);
  prm.limits.limited.fill(false);
  prm.lambda_max = 0.1f;
  prm.sigma_threshold = 0.01f;
  JointArray comfy = homeQ(a);
  comfy[1] -= 0.3f, comfy[2] += 0.4f;
  float p[3], z[3];
  toolPointAndAxis(s.engine(), comfy, p, z);
  const float t1[3] = {p[0] + 0.01f, p[1], p[2]};
  EXPECT_FALSE(s.engine().stepPose(comfy, t1, z, prm).flags & kDampingRaised);
  JointArray stretched{};
  stretched[1] = 90 * kDeg;
  stretched[3] = -90 * kDeg;  // links and tool in one vertical line
  toolPointAndAxis(s.engine(), stretched, p, z);
  const float t2[3] = {p[0], p[1], p[2] + 0.05f};
  EXPECT_TRUE(s.engine().stepPose(stretched, t2, z, prm).flags & kDampingRaised);
}

TEST(PoseStep, PositionClampKeepsTheDirectionOfAHugeTarget) {
  // |target - p| overflows float beyond ~1e19 m; the clamp must still point
  // the step at the target (it used to collapse the step to zero).
  const ArmDescriptor& a = arm("lynx6");
  for (bool pose : {false, true}) {
    ArmSolver s(a);
    IkParams prm = bare(a);
    JointArray q = homeQ(a);
    float p0[3], z[3];
    toolPointAndAxis(s.engine(), q, p0, z);
    const float target[3] = {3e38f, -3e38f, 3e38f};
    const StepReport rep = pose ? s.engine().stepPose(q, target, z, prm) : s.engine().step(q, target, prm);
    EXPECT_TRUE(rep.flags & kTargetClamped);
    EXPECT_FLOAT_EQ(rep.error, prm.max_target_distance);
    float p1[3];
    toolPointAndAxis(s.engine(), q, p1, z);
    const float d[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
    EXPECT_GT(d[0] - d[1] + d[2], 1e-3f) << (pose ? "pose" : "position") << " step went nowhere";
  }
}

TEST(PoseStep, SmallLambdaStaysUsableWithFewerJointsThanTaskRows) {
  // 5 rows, 4 IK joints: the task-space matrix J W^-1 J^T is singular by
  // construction, so solving it would leave lambda^2 plus float noise on a
  // pivot (13 of 2000 random steps rejected on the Lynx 6 at lambda 1e-5,
  // 88 on the Workpartner). The joint-space form has no such zero.
  for (const char* name : {"lynx6", "workpartner"}) {
    const ArmDescriptor& a = arm(name);
    ArmSolver s(a);
    std::mt19937 rng(1);
    std::normal_distribution<float> n(0.f, 1.f);
    for (float lam : {1e-4f, 1e-5f, 1e-6f, 1e-8f}) {
      int rejected = 0;
      for (int t = 0; t < 2000; ++t) {
        JointArray q = randomQ(a, rng, 0.05f);
        IkParams prm = bare(a);
        prm.lambda = lam;
        float p[3], z[3];
        toolPointAndAxis(s.engine(), q, p, z);
        const float target[3] = {p[0] + 0.01f * n(rng), p[1] + 0.01f * n(rng), p[2] + 0.01f * n(rng)};
        const float axis[3] = {n(rng), n(rng), n(rng)};
        s.engine().reset();
        if (s.engine().stepPose(q, target, axis, prm).flags & kRejectedInput) ++rejected;
        for (int i = 0; i < a.joints; ++i) ASSERT_TRUE(std::isfinite(q[i]));
      }
      EXPECT_EQ(rejected, 0) << name << " lambda " << lam;
    }
  }
}

namespace {

// A 6-joint arm (PUMA 560 geometry, modified DH, no limits) for the other
// form of the pose step: more joints than rows, solved in task space.
ArmDescriptor puma() {
  ArmDescriptor a{};
  a.name = "puma";
  a.title = "PUMA 560 (test only)";
  a.joints = 6;
  const float h = 90 * kDeg;
  const DhRow rows[6] = {{0, 0, 0, 0, JointType::Revolute},          {-h, 0, 0, 0, JointType::Revolute},
                         {0, 0.4318f, 0.15f, 0, JointType::Revolute}, {-h, 0.0203f, 0.4318f, 0, JointType::Revolute},
                         {h, 0, 0, 0, JointType::Revolute},          {-h, 0, 0, 0, JointType::Revolute}};
  const float home[6] = {0, -0.5f, 0.8f, 0, 0.7f, 0};
  for (int i = 0; i < 6; ++i) {
    a.joint[i].name = "j";
    a.joint[i].dh = rows[i];
    a.joint[i].limited = false;
    a.joint[i].home = home[i];
  }
  a.tool[2] = 0.1f;
  a.defaults.lambda = 0.05f;
  a.defaults.max_target_distance = 0.05f;
  a.defaults.wrist_rotate = -1;
  return a;
}

}  // namespace

TEST(PoseStep, SixJointArmTakesTheTaskSpaceFormAndAgreesWithItsDefinition) {
  const ArmDescriptor a = puma();
  checkAgainstFiniteDifferences<6>(a);
  ArmSolver s(a);
  std::mt19937 rng(8);
  int reached = 0;
  for (int t = 0; t < 50; ++t) {
    const JointArray goal = reachableGoal(a, rng, 0.5f);
    float gp[3], gz[3];
    toolPointAndAxis(s.engine(), goal, gp, gz);
    JointArray q = homeQ(a);
    IkParams prm = bare(a);
    s.engine().reset();
    for (int k = 0; k < 2000; ++k) s.engine().stepPose(q, gp, gz, prm);
    float p[3], z[3];
    toolPointAndAxis(s.engine(), q, p, z);
    if (norm3(p, gp) < 1e-3 && angleBetween(z, gz) < 1 * kDeg) ++reached;
  }
  EXPECT_GE(reached, 45);
}
