// Forward kinematics of a serial chain described by modified DH rows (Craig's
// convention, eq. A.5 of the source with its erratum fixed: row 3 column 2 is
// cos(theta)*sin(alpha)), and the analytic Jacobians built from it.
//
// There is one chain recursion, walkChain(); every output (tool point, tool
// rotation, every joint frame, the 3xN position and the 6xN geometric
// Jacobian) is read off that one pass, so there is no second kinematics to
// keep in step with the first.
//
// Fixed-size Eigen types only: no heap, N known at compile time.
#pragma once

#include <array>
#include <cmath>

#include "wiiarm/eigen_compat.h"
#include "wiiarm/joint_types.h"
#include "wiiarm/sin_cos.h"

// The per-step helpers below must inline into the step: out of line, the
// chain pass would write every axis and origin to memory for the caller to
// read back (about 10 % more instructions per step, measured with callgrind).
#if defined(__GNUC__)
#define WIIARM_HOT_INLINE inline __attribute__((always_inline))
#else
#define WIIARM_HOT_INLINE inline
#endif

namespace wiiarm {

// The scalar is a template parameter so tests can run the very same code in
// double as a reference; the firmware only ever uses float.
template <typename S = float>
using Vec3T = Eigen::Matrix<S, 3, 1>;
using Vec3 = Vec3T<float>;
template <typename S = float>
using Mat3T = Eigen::Matrix<S, 3, 3>;
using Mat3 = Mat3T<float>;
template <int N, typename S = float>
using VecN = Eigen::Matrix<S, N, 1>;
// Position Jacobian d p / d q, base frame.
template <int N, typename S = float>
using Jacobian = Eigen::Matrix<S, 3, N>;
// Geometric Jacobian: rows vx vy vz (of the tool point) and wx wy wz (angular
// velocity of the tool frame), base frame; the convention of KDL's
// ChainJntToJacSolver and of RTB's jacob0.
template <int N, typename S = float>
using Jacobian6 = Eigen::Matrix<S, 6, N>;

// Pose of a frame in the base frame: origin p, rotation R whose columns are
// the frame's x, y and z axes.
template <typename S = float>
struct FrameT {
  Vec3T<S> p;
  Mat3T<S> R;
};

template <int N>
struct Chain {
  std::array<DhRow, N> rows;
  Vec3 tool;  // fixed tool point, expressed in the last joint frame
  // cos/sin of each alpha(i-1): constant per arm, so computed once here
  // rather than twice per joint per control step.
  std::array<float, N> cos_alpha;
  std::array<float, N> sin_alpha;
};

template <int N>
Chain<N> makeChain(const std::array<DhRow, N>& rows, const Vec3& tool) {
  Chain<N> c{rows, tool, {}, {}};
  for (int i = 0; i < N; ++i) {
    c.cos_alpha[i] = std::cos(rows[i].alpha);
    c.sin_alpha[i] = std::sin(rows[i].alpha);
    // alpha is 0 or +-90 deg on every arm here: make those exact, so that a
    // 90 deg twist does not leak 4e-8 of the neighbouring axis.
    if (std::fabs(c.cos_alpha[i]) < 1e-7f) c.cos_alpha[i] = 0.f;
    if (std::fabs(c.sin_alpha[i]) < 1e-7f) c.sin_alpha[i] = 0.f;
  }
  return c;
}

// The chain recursion. Eq. A.5 as column operations on the running rotation
// R = [x y z] and origin p:
//   R <- R * RotX(alpha):  y' = ca*y + sa*z,  z' = -sa*y + ca*z
//   R <- R * RotZ(theta):  x' = ct*x + st*y', y'' = -st*x + ct*y'
//   p <- p + a*x + d*z'    (column 4 of eq. A.5: R * (a, -sa*d, ca*d))
// which is ~36 multiply-adds per joint instead of a 3x3 product. Plain arrays
// rather than Eigen 3-vectors: this is the hot path of every control step, and
// scalar loops over 3 floats compile to straight-line code (about half the
// instructions of the expression templates at -O2).
//
// After joint i, visit(i, k, x[k], y[k], z[k], p[k]) for k = 0, 1, 2 sees
// component k of joint frame i: z is joint i's axis, p lies on it (frame i of
// Craig's numbering, 0-based like the joints). At the end last(x, y, z, p)
// sees the last joint frame, which the tool shares except for its origin.
// Both are inlined into the unrolled loop: what they do not store costs
// nothing, and the running frame stays in registers.
template <int N, typename S, typename Visit, typename Last>
WIIARM_HOT_INLINE void walkChain(const Chain<N>& chain, const VecN<N, S>& q, Visit&& visit, Last&& last) {
  S x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
  S p[3] = {0, 0, 0};
  for (int i = 0; i < N; ++i) {
    const DhRow& row = chain.rows[i];
    const bool prismatic = row.type == JointType::Prismatic;
    const S theta = prismatic ? S(row.theta) : S(row.theta) + q[i];
    const S d = prismatic ? S(row.d) + q[i] : S(row.d);
    const S a = S(row.a);
    const S ca = S(chain.cos_alpha[i]), sa = S(chain.sin_alpha[i]);
    S st, ct;
    sinCos(theta, st, ct);  // one range reduction for both (sin_cos.h)
#pragma GCC unroll 3
    for (int k = 0; k < 3; ++k) {
      const S y1 = ca * y[k] + sa * z[k];
      const S z1 = ca * z[k] - sa * y[k];
      p[k] += a * x[k] + d * z1;
      const S x2 = ct * x[k] + st * y1;
      y[k] = ct * y1 - st * x[k];
      x[k] = x2;
      z[k] = z1;
      visit(i, k, x[k], y[k], z[k], p[k]);
    }
  }
  last(static_cast<const S*>(x), static_cast<const S*>(y), static_cast<const S*>(z),
       static_cast<const S*>(p));
}

// Joint axes and origins of one pass, kept so the Jacobians need no second
// pass through the trigonometry, plus the tool frame.
template <int N, typename S = float>
struct ChainPose {
  S axis[N][3];    // z of joint frame i (joint i's axis), base frame
  S origin[N][3];  // origin of joint frame i
  S x[3], y[3], z[3];  // tool frame axes (those of the last joint frame)
  S tool[3];       // tool point
};

template <int N, typename S>
WIIARM_HOT_INLINE void chainPose(const Chain<N>& chain, const VecN<N, S>& q, ChainPose<N, S>& out) {
  const S tx = S(chain.tool[0]), ty = S(chain.tool[1]), tz = S(chain.tool[2]);
  walkChain<N, S>(
      chain, q,
      [&](int i, int k, S, S, S zk, S pk) {
        out.axis[i][k] = zk;
        out.origin[i][k] = pk;
      },
      [&](const S* x, const S* y, const S* z, const S* p) {
#pragma GCC unroll 3
        for (int k = 0; k < 3; ++k) {
          out.x[k] = x[k], out.y[k] = y[k], out.z[k] = z[k];
          out.tool[k] = p[k] + tx * x[k] + ty * y[k] + tz * z[k];
        }
      });
}

// Column i of the position Jacobian: z_i x (p_tool - o_i) for a revolute
// joint, z_i for a prismatic one.
template <int N, typename S, typename Jac>
WIIARM_HOT_INLINE void positionJacobian(const Chain<N>& chain, const S (&axis)[N][3],
                                        const S (&origin)[N][3], const S* tool, Jac& jac) {
  for (int i = 0; i < N; ++i) {
    const S* w = axis[i];
    if (chain.rows[i].type == JointType::Prismatic) {
      jac(0, i) = w[0];
      jac(1, i) = w[1];
      jac(2, i) = w[2];
      continue;
    }
    const S r0 = tool[0] - origin[i][0], r1 = tool[1] - origin[i][1], r2 = tool[2] - origin[i][2];
    jac(0, i) = w[1] * r2 - w[2] * r1;
    jac(1, i) = w[2] * r0 - w[0] * r2;
    jac(2, i) = w[0] * r1 - w[1] * r0;
  }
}

// End-effector position for joint values q, and (if jac != nullptr) the
// position Jacobian d p / d q in the base frame. The position task's path.
template <int N, typename S = float>
void forwardKinematics(const Chain<N>& chain, const VecN<N, S>& q, Vec3T<S>& p_out,
                       Jacobian<N, S>* jac) {
  S axis[N][3];
  S origin[N][3];
  const S tx = S(chain.tool[0]), ty = S(chain.tool[1]), tz = S(chain.tool[2]);
  walkChain<N, S>(
      chain, q,
      [&](int i, int k, S, S, S zk, S pk) {
        axis[i][k] = zk;
        origin[i][k] = pk;
      },
      [&](const S* x, const S* y, const S* z, const S* p) {
#pragma GCC unroll 3
        for (int k = 0; k < 3; ++k) p_out[k] = p[k] + tx * x[k] + ty * y[k] + tz * z[k];
      });
  if (jac != nullptr) positionJacobian<N, S>(chain, axis, origin, p_out.data(), *jac);
}

// Everything about a pose: the tool frame; if frames != nullptr, every joint
// frame (frames[i] for joint i, as walkChain describes); if jac6 != nullptr,
// the geometric Jacobian (angular rows: z_i for a revolute joint, 0 for a
// prismatic one).
template <int N, typename S = float>
void forwardFrames(const Chain<N>& chain, const VecN<N, S>& q, FrameT<S>& tool,
                   FrameT<S>* frames = nullptr, Jacobian6<N, S>* jac6 = nullptr) {
  ChainPose<N, S> cp{};  // {}: GCC cannot see the chain pass fill it for N = 1
  const S tx = S(chain.tool[0]), ty = S(chain.tool[1]), tz = S(chain.tool[2]);
  walkChain<N, S>(
      chain, q,
      [&](int i, int k, S xk, S yk, S zk, S pk) {
        cp.axis[i][k] = zk;
        cp.origin[i][k] = pk;
        if (frames != nullptr) {
          frames[i].p[k] = pk;
          frames[i].R(k, 0) = xk;
          frames[i].R(k, 1) = yk;
          frames[i].R(k, 2) = zk;
        }
      },
      [&](const S* x, const S* y, const S* z, const S* p) {
        for (int k = 0; k < 3; ++k) {
          cp.tool[k] = p[k] + tx * x[k] + ty * y[k] + tz * z[k];
          tool.p[k] = cp.tool[k];
          tool.R(k, 0) = x[k];
          tool.R(k, 1) = y[k];
          tool.R(k, 2) = z[k];
        }
      });
  if (jac6 != nullptr) {
    auto top = jac6->template topRows<3>();
    positionJacobian<N, S>(chain, cp.axis, cp.origin, cp.tool, top);
    for (int i = 0; i < N; ++i) {
      const bool prismatic = chain.rows[i].type == JointType::Prismatic;
#pragma GCC unroll 3
      for (int k = 0; k < 3; ++k) (*jac6)(3 + k, i) = prismatic ? S(0) : cp.axis[i][k];
    }
  }
}

}  // namespace wiiarm
