// Helpers for the solver suites: every arm as a (descriptor, solver) pair,
// random joint values inside the limits, and a double-precision reference of
// the WDLS closed form computed independently of the solver's code path.
#pragma once

#include <random>

#include "wiiarm/arm_model.h"
#include "wiiarm/generated/all_arms.h"

namespace wiiarm::testing {

inline const ArmDescriptor& arm(const char* name) {
  for (const ArmDescriptor* a : kAllArms)
    if (std::string(a->name) == name) return *a;
  throw std::runtime_error(std::string("no arm ") + name);
}

// Limits used for random sampling: the arm's own, or +-pi (1.5 m prismatic)
// for joints without limits.
inline void samplingRange(const ArmDescriptor& a, int i, float& lo, float& hi) {
  const JointSpec& j = a.joint[i];
  if (j.limited) {
    lo = j.min;
    hi = j.max;
  } else if (j.dh.type == JointType::Prismatic) {
    lo = 0.f;
    hi = 1.5f;
  } else {
    lo = -3.14159265f;
    hi = 3.14159265f;
  }
}

inline JointArray randomQ(const ArmDescriptor& a, std::mt19937& rng, float margin = 0.02f) {
  JointArray q{};
  for (int i = 0; i < a.joints; ++i) {
    float lo, hi;
    samplingRange(a, i, lo, hi);
    const float m = margin * (hi - lo);
    q[i] = std::uniform_real_distribution<float>(lo + m, hi - m)(rng);
  }
  return q;
}

inline JointArray homeQ(const ArmDescriptor& a) {
  JointArray q{};
  for (int i = 0; i < a.joints; ++i) q[i] = a.joint[i].home;
  return q;
}

// Reference FK + Jacobian in double through the same MDH template (its
// correctness is established separately against hand-derived poses, finite
// differences and, in pytest, an independent robotics library).
template <int N>
void referenceFk(const ArmDescriptor& a, const JointArray& q, Eigen::Vector3d& p,
                 Eigen::Matrix<double, 3, N>& J) {
  VecN<N, double> qd;
  for (int i = 0; i < N; ++i) qd[i] = q[i];
  forwardKinematics<N, double>(chainOf<N>(a), qd, p, &J);
}

// dq = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 dX, written out with dense
// inverses in double — the textbook form, not the solver's LLT path.
template <int N>
Eigen::Matrix<double, N, 1> referenceStep(const Eigen::Matrix<double, 3, N>& J,
                                          const Eigen::Matrix<double, N, 1>& winv,
                                          const Eigen::Vector3d& dx, double lambda) {
  const Eigen::Matrix<double, N, N> Winv = winv.asDiagonal();
  const Eigen::Matrix3d A = J * Winv * J.transpose() + lambda * lambda * Eigen::Matrix3d::Identity();
  return Winv * J.transpose() * A.inverse() * dx;
}

}  // namespace wiiarm::testing

namespace wiiarm::testing {

template <int N>
VecN<N, double> toVecD(const JointArray& q) {
  VecN<N, double> v;
  for (int i = 0; i < N; ++i) v[i] = q[i];
  return v;
}

// Tool frame in double (the kinematics itself is checked against hand-derived
// poses, a published anchor and, in pytest, Peter Corke's Robotics Toolbox).
template <int N>
FrameT<double> referenceToolFrame(const ArmDescriptor& a, const JointArray& q) {
  FrameT<double> t;
  forwardFrames<N, double>(chainOf<N>(a), toVecD<N>(q), t);
  return t;
}

// The 6xN geometric Jacobian by central differences of forward kinematics
// alone: position rows from dp/dq, angular rows from dR/dq R^T = [w]x.
template <int N>
Eigen::Matrix<double, 6, N> finiteDifferenceJacobian6(const ArmDescriptor& a, const JointArray& q,
                                                      double h = 1e-6) {
  const Chain<N> chain = chainOf<N>(a);
  Eigen::Matrix<double, 6, N> J;
  for (int c = 0; c < N; ++c) {
    VecN<N, double> qp = toVecD<N>(q), qm = qp;
    qp[c] += h;
    qm[c] -= h;
    FrameT<double> fp, fm, f0;
    forwardFrames<N, double>(chain, qp, fp);
    forwardFrames<N, double>(chain, qm, fm);
    forwardFrames<N, double>(chain, toVecD<N>(q), f0);
    J.template block<3, 1>(0, c) = (fp.p - fm.p) / (2 * h);
    const Eigen::Matrix3d W = (fp.R - fm.R) / (2 * h) * f0.R.transpose();  // skew(w)
    J(3, c) = 0.5 * (W(2, 1) - W(1, 2));
    J(4, c) = 0.5 * (W(0, 2) - W(2, 0));
    J(5, c) = 0.5 * (W(1, 0) - W(0, 1));
  }
  return J;
}

// The pose step written from its definition, in double, with the Jacobian
// from finite differences: task rows [p; x.w; y.w], error [target - p;
// x.(z x a); y.(z x a)], rows scaled by the task weights, then the textbook
// dq = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 e with dense inverses. For
// axes within the clamp angle (no saturation, no clamp of the target).
template <int N>
VecN<N, double> referencePoseStep(const ArmDescriptor& a, const JointArray& q, const float target[3],
                                  const float axis[3], const VecN<N, double>& winv,
                                  const std::array<float, 5>& weight, double lambda) {
  const Eigen::Matrix<double, 6, N> J6 = finiteDifferenceJacobian6<N>(a, q);
  const FrameT<double> t = referenceToolFrame<N>(a, q);
  const Eigen::Vector3d x = t.R.col(0), y = t.R.col(1), z = t.R.col(2);
  const Eigen::Vector3d ad = Eigen::Vector3d(axis[0], axis[1], axis[2]).normalized();
  Eigen::Matrix<double, 5, N> J;
  J.template topRows<3>() = J6.template topRows<3>();
  J.row(3) = x.transpose() * J6.template bottomRows<3>();
  J.row(4) = y.transpose() * J6.template bottomRows<3>();
  const Eigen::Vector3d eo = z.cross(ad);
  Eigen::Matrix<double, 5, 1> e;
  e << target[0] - t.p[0], target[1] - t.p[1], target[2] - t.p[2], x.dot(eo), y.dot(eo);
  for (int r = 0; r < 5; ++r) {
    J.row(r) *= weight[r];
    e[r] *= weight[r];
  }
  const Eigen::Matrix<double, N, N> Winv = winv.asDiagonal();
  const Eigen::Matrix<double, 5, 5> A =
      J * Winv * J.transpose() + lambda * lambda * Eigen::Matrix<double, 5, 5>::Identity();
  return Winv * J.transpose() * A.inverse() * e;
}

inline double angleBetween(const float a[3], const float b[3]) {
  Eigen::Vector3d u(a[0], a[1], a[2]), v(b[0], b[1], b[2]);
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

// Tool point and tool z axis of q through the runtime interface.
inline void toolPointAndAxis(IkEngine& e, const JointArray& q, float p[3], float z[3]) {
  Frame t;
  e.forwardFrames(q, t);
  for (int k = 0; k < 3; ++k) p[k] = t.p[k], z[k] = t.R[k][2];
}

}  // namespace wiiarm::testing
