// Forward kinematics at poses derived by hand from the SPEC's DH tables, and
// the analytic Jacobian against finite differences of FK.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "solver_test_support.h"

using namespace wiiarm;
using namespace wiiarm::testing;

namespace {

constexpr float kDeg = 3.14159265358979f / 180.f;

Eigen::Vector3f fk(const ArmDescriptor& a, const JointArray& q) {
  ArmSolver s(a);
  float p[3];
  s.engine().forward(q, p);
  return {p[0], p[1], p[2]};
}

void expectNear(const Eigen::Vector3f& got, float x, float y, float z) {
  EXPECT_NEAR(got.x(), x, 1e-5f);
  EXPECT_NEAR(got.y(), y, 1e-5f);
  EXPECT_NEAR(got.z(), z, 1e-5f);
}

}  // namespace

TEST(ForwardKinematics, Lynx6AtZeroIsStretchedForward) {
  // d0 = 0.05, a2 = a3 = 0.121, tool 0.146 along z: (0.242, 0, 0.05 + 0.146).
  expectNear(fk(arm("lynx6"), JointArray{}), 0.242f, 0.f, 0.196f);
}

TEST(ForwardKinematics, Lynx6ShoulderUp) {
  // theta1 = 90 deg turns x2 straight up: upper arm and forearm vertical
  // (0.05 + 2 * 0.121), the tool axis then points along -x.
  JointArray q{};
  q[1] = 90 * kDeg;
  expectNear(fk(arm("lynx6"), q), -0.146f, 0.f, 0.292f);
}

TEST(ForwardKinematics, Lynx6WaistTurnsAboutZ) {
  JointArray q{};
  q[0] = 90 * kDeg;
  expectNear(fk(arm("lynx6"), q), 0.f, 0.242f, 0.196f);
}

TEST(ForwardKinematics, Lynx6WristRotateLeavesToolPoint) {
  JointArray q{};
  q[1] = 100 * kDeg;
  q[2] = -60 * kDeg;
  const Eigen::Vector3f p0 = fk(arm("lynx6"), q);
  q[4] = 120 * kDeg;
  EXPECT_LT((fk(arm("lynx6"), q) - p0).norm(), 1e-6f);
}

TEST(ForwardKinematics, KeslaAtZeroAndExtended) {
  // Slew at d1 = 2.29; jib a = 3.8 along x; alpha3 = 90 and theta4 = -180
  // make z4 point down, so tool (2.7) and extension d4 hang below the jib tip.
  const ArmDescriptor& k = arm("kesla2024");
  JointArray q{};
  expectNear(fk(k, q), 3.8f, 0.f, 2.29f - 2.7f);
  q[3] = 0.5f;
  expectNear(fk(k, q), 3.8f, 0.f, 2.29f - 3.2f);
}

TEST(ForwardKinematics, KeslaBoomUp) {
  // theta2 = 90 deg points the jib (x2) straight up: jib tip at z = 2.29 + 3.8.
  // z4 = R3 Rx(90) Rz(-180) e_z = -y3 = +x, so the tool points forward.
  const ArmDescriptor& k = arm("kesla2024");
  JointArray q{};
  q[1] = 90 * kDeg;
  expectNear(fk(k, q), 2.7f, 0.f, 2.29f + 3.8f);
}

TEST(ForwardKinematics, WorkpartnerAtZero) {
  // a0 = 0.2 shifts joint 1's axis, then 0.3 + 0.3 along x, no tool.
  expectNear(fk(arm("workpartner"), JointArray{}), 0.8f, 0.f, 0.f);
}

TEST(ForwardKinematics, WorkpartnerFirstJointRotatesAboutShiftedAxis) {
  JointArray q{};
  q[0] = 90 * kDeg;
  expectNear(fk(arm("workpartner"), q), 0.2f, 0.6f, 0.f);
}

template <int N>
void checkJacobian(const ArmDescriptor& a) {
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 200; ++trial) {
    const JointArray q = randomQ(a, rng);
    Eigen::Vector3d p;
    Eigen::Matrix<double, 3, N> Jref;
    referenceFk<N>(a, q, p, Jref);
    ArmSolver s(a);
    float p_f[3], J_f[3 * N];
    s.engine().forward(q, p_f, J_f);
    for (int c = 0; c < N; ++c) {
      // Central differences in double: O(h^2) truncation, ~1e-10 here.
      const double h = 1e-6;
      VecN<N, double> qp, qm;
      for (int i = 0; i < N; ++i) qp[i] = qm[i] = q[i];
      qp[c] += h;
      qm[c] -= h;
      Eigen::Vector3d pp, pm;
      forwardKinematics<N, double>(chainOf<N>(a), qp, pp, nullptr);
      forwardKinematics<N, double>(chainOf<N>(a), qm, pm, nullptr);
      const Eigen::Vector3d fd = (pp - pm) / (2 * h);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(Jref(r, c), fd[r], 1e-6) << a.name << " col " << c;
        EXPECT_NEAR(J_f[r * N + c], fd[r], 2e-5 * (1 + std::abs(fd[r]))) << a.name << " col " << c;
      }
    }
  }
}

TEST(Jacobian, MatchesFiniteDifferencesForEveryArm) {
  for (const ArmDescriptor* a : kAllArms) {
    switch (a->joints) {
      case 4: checkJacobian<4>(*a); break;
      case 5: checkJacobian<5>(*a); break;
      case 6: checkJacobian<6>(*a); break;
      default: FAIL() << "unexpected joint count " << int(a->joints);
    }
  }
}

TEST(Jacobian, Lynx6WristRotateColumnIsZero) {
  std::mt19937 rng(7);
  const ArmDescriptor& a = arm("lynx6");
  for (int t = 0; t < 100; ++t) {
    Eigen::Vector3d p;
    Eigen::Matrix<double, 3, 5> J;
    referenceFk<5>(a, randomQ(a, rng), p, J);
    EXPECT_LT(J.col(4).norm(), 1e-12);
  }
}

// ---- Frames: tool rotation and every joint frame, from the same pass ----

TEST(Frames, Lynx6ToolRotationAtZeroAndAtThePublishedAnchor) {
  // RTB (and PyKDL, Pinocchio, ikpy) on the Lynx 6 MDH table: identity at
  // q = 0, and this rotation at q1 (research notes, "IK anchors" section 3).
  ArmSolver s(arm("lynx6"));
  Frame t;
  s.engine().forwardFrames(JointArray{}, t);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(t.R[r][c], r == c ? 1.f : 0.f, 1e-7f);
  const JointArray q1{0.3f, 1.2f, -1.0f, -0.8f, 0.2f};
  s.engine().forwardFrames(q1, t);
  const float R1[3][3] = {{0.714045f, -0.446275f, 0.539424f},
                          {0.428838f, 0.887837f, 0.166863f},
                          {-0.553387f, 0.112177f, 0.825336f}};
  const float p1[3] = {0.233934f, 0.072364f, 0.307315f};
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(t.p[r], p1[r], 2e-6f);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(t.R[r][c], R1[r][c], 2e-6f) << r << "," << c;
  }
}

template <int N>
void checkFrames(const ArmDescriptor& a) {
  std::mt19937 rng(99);
  ArmSolver s(a);
  for (int trial = 0; trial < 100; ++trial) {
    const JointArray q = randomQ(a, rng);
    Frame tool, f[kMaxJoints];
    float J6[6 * N], J3[3 * N], p[3];
    s.engine().forwardFrames(q, tool, f, J6);
    s.engine().forward(q, p, J3);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(p[k], tool.p[k]) << "forward() and forwardFrames() differ";
    for (int k = 0; k < 3 * N; ++k) EXPECT_EQ(J3[k], J6[k]) << "position rows differ";
    for (int i = 0; i < N; ++i) {
      // Orthonormal, right-handed.
      Eigen::Matrix3f R;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R(r, c) = f[i].R[r][c];
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3f::Identity()).norm(), 1e-5f) << a.name << " frame " << i;
      EXPECT_NEAR(R.determinant(), 1.f, 1e-5f);
      // z of frame i is joint i's axis: the angular Jacobian column (revolute),
      // the position column (prismatic); a revolute column is z x (p - o).
      const Eigen::Vector3f z = R.col(2), o(f[i].p[0], f[i].p[1], f[i].p[2]), pt(p[0], p[1], p[2]);
      const Eigen::Vector3f lin(J6[0 * N + i], J6[1 * N + i], J6[2 * N + i]);
      const Eigen::Vector3f ang(J6[3 * N + i], J6[4 * N + i], J6[5 * N + i]);
      if (a.joint[i].dh.type == JointType::Prismatic) {
        EXPECT_LT((lin - z).norm(), 1e-6f);
        EXPECT_LT(ang.norm(), 1e-9f);
      } else {
        EXPECT_LT((ang - z).norm(), 1e-6f);
        EXPECT_LT((lin - z.cross(pt - o)).norm(), 1e-5f);
      }
    }
    // The tool frame is the last joint frame moved to the tool point and
    // turned by the tool rotation (URDF rpy: Rz(yaw) Ry(pitch) Rx(roll));
    // without one, exactly the last joint frame's axes.
    const Frame& last = f[N - 1];
    const bool rotated = a.tool_rpy[0] != 0.f || a.tool_rpy[1] != 0.f || a.tool_rpy[2] != 0.f;
    const Eigen::Matrix3f Rt = (Eigen::AngleAxisf(a.tool_rpy[2], Eigen::Vector3f::UnitZ()) *
                                Eigen::AngleAxisf(a.tool_rpy[1], Eigen::Vector3f::UnitY()) *
                                Eigen::AngleAxisf(a.tool_rpy[0], Eigen::Vector3f::UnitX())).toRotationMatrix();
    for (int r = 0; r < 3; ++r) {
      float moved = last.p[r];
      for (int c = 0; c < 3; ++c) {
        float want = 0.f;
        for (int k = 0; k < 3; ++k) want += last.R[r][k] * Rt(k, c);
        if (rotated) EXPECT_NEAR(tool.R[r][c], want, 1e-6f) << a.name;
        else EXPECT_EQ(tool.R[r][c], last.R[r][c]);
        moved += last.R[r][c] * a.tool[c];
      }
      EXPECT_NEAR(tool.p[r], moved, 1e-6f);
    }
    // Consecutive frames obey the MDH link transform: frame i's origin is
    // frame i-1's plus a(i-1) along x(i-1) plus d(i) along z(i).
    for (int i = 1; i < N; ++i) {
      const DhRow& row = a.joint[i].dh;
      const float d = row.type == JointType::Prismatic ? row.d + q[i] : row.d;
      for (int r = 0; r < 3; ++r)
        EXPECT_NEAR(f[i].p[r], f[i - 1].p[r] + row.a * f[i - 1].R[r][0] + d * f[i].R[r][2], 1e-5f)
            << a.name << " frame " << i;
    }
  }
}

TEST(Frames, JointFramesAgreeWithTheJacobianAndTheDhTable) {
  for (const ArmDescriptor* a : kAllArms) {
    if (a->joints == 4) checkFrames<4>(*a);
    else if (a->joints == 5) checkFrames<5>(*a);
    else checkFrames<6>(*a);
  }
}

template <int N>
void checkJacobian6(const ArmDescriptor& a) {
  std::mt19937 rng(4321);
  ArmSolver s(a);
  for (int trial = 0; trial < 200; ++trial) {
    const JointArray q = randomQ(a, rng);
    const Eigen::Matrix<double, 6, N> fd = finiteDifferenceJacobian6<N>(a, q);
    Frame tool;
    float J6[6 * N];
    s.engine().forwardFrames(q, tool, nullptr, J6);
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < N; ++c)
        EXPECT_NEAR(J6[r * N + c], fd(r, c), 2e-5 * (1 + std::abs(fd(r, c)))) << a.name << " row " << r << " col " << c;
  }
}

TEST(Jacobian, GeometricJacobianMatchesFiniteDifferencesOfTheFrames) {
  for (const ArmDescriptor* a : kAllArms) {
    if (a->joints == 4) checkJacobian6<4>(*a);
    else if (a->joints == 5) checkJacobian6<5>(*a);
    else checkJacobian6<6>(*a);
  }
}
