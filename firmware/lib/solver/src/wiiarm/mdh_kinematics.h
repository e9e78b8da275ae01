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

// A fixed rigid transform: rotation R (row-major, columns are the frame's
// axes) and origin t. `moved` is false for the identity (the base) or for a
// rotation-free tool: decided when the chain is made, so an arm without them
// pays one predictable branch per call and none of the multiplies.
struct FixedFrame {
  float R[3][3];
  float t[3];
  bool moved;
};

// URDF's fixed-axis roll, pitch, yaw (rad): R = RotZ(yaw) RotY(pitch) RotX(roll).
inline void rpyMatrix(const float rpy[3], float R[3][3]) {
  const float cr = std::cos(rpy[0]), sr = std::sin(rpy[0]);
  const float cp = std::cos(rpy[1]), sp = std::sin(rpy[1]);
  const float cy = std::cos(rpy[2]), sy = std::sin(rpy[2]);
  R[0][0] = cy * cp, R[0][1] = cy * sp * sr - sy * cr, R[0][2] = cy * sp * cr + sy * sr;
  R[1][0] = sy * cp, R[1][1] = sy * sp * sr + cy * cr, R[1][2] = sy * sp * cr - cy * sr;
  R[2][0] = -sp, R[2][1] = cp * sr, R[2][2] = cp * cr;
}

inline FixedFrame makeFixedFrame(const float xyz[3], const float rpy[3], bool with_translation) {
  FixedFrame f{};
  rpyMatrix(rpy, f.R);
  for (int k = 0; k < 3; ++k) f.t[k] = xyz[k];
  f.moved = rpy[0] != 0.f || rpy[1] != 0.f || rpy[2] != 0.f ||
            (with_translation && (xyz[0] != 0.f || xyz[1] != 0.f || xyz[2] != 0.f));
  return f;
}

template <int N>
struct Chain {
  std::array<DhRow, N> rows;
  Vec3 tool;  // fixed tool point, expressed in the last joint frame
  // cos/sin of each alpha(i-1): constant per arm, so computed once here
  // rather than twice per joint per control step.
  std::array<float, N> cos_alpha;
  std::array<float, N> sin_alpha;
  // Frame 0 of the DH rows in the arm's base frame (the URDF's base link):
  // a general serial chain needs a full 6-DoF transform before the first
  // row (Khalil-Kleinfinger). Identity on the thesis arms.
  FixedFrame base;
  // Rotation of the tool frame relative to the last joint frame (t unused:
  // the tool point is `tool`). The tool axis of the pose task is this
  // frame's z. Identity on the thesis arms.
  FixedFrame tool_rotation;
};

template <int N>
Chain<N> makeChain(const std::array<DhRow, N>& rows, const Vec3& tool, const float tool_rpy[3] = nullptr,
                   const float base_xyz[3] = nullptr, const float base_rpy[3] = nullptr) {
  static constexpr float kZero[3] = {0.f, 0.f, 0.f};
  Chain<N> c{rows, tool, {}, {}, {}, {}};
  for (int i = 0; i < N; ++i) {
    c.cos_alpha[i] = std::cos(rows[i].alpha);
    c.sin_alpha[i] = std::sin(rows[i].alpha);
    // alpha is 0 or +-90 deg on every arm here: make those exact, so that a
    // 90 deg twist does not leak 4e-8 of the neighbouring axis.
    if (std::fabs(c.cos_alpha[i]) < 1e-7f) c.cos_alpha[i] = 0.f;
    if (std::fabs(c.sin_alpha[i]) < 1e-7f) c.sin_alpha[i] = 0.f;
  }
  c.base = makeFixedFrame(base_xyz ? base_xyz : kZero, base_rpy ? base_rpy : kZero, true);
  c.tool_rotation = makeFixedFrame(kZero, tool_rpy ? tool_rpy : kZero, false);
  return c;
}

// v <- R v (+ t for a point): from frame 0 of the rows to the base frame.
template <typename S>
WIIARM_HOT_INLINE void toBase(const FixedFrame& f, S* v, bool point) {
  const S v0 = v[0], v1 = v[1], v2 = v[2];
#pragma GCC unroll 3
  for (int k = 0; k < 3; ++k)
    v[k] = S(f.R[k][0]) * v0 + S(f.R[k][1]) * v1 + S(f.R[k][2]) * v2 + (point ? S(f.t[k]) : S(0));
}

// The tool frame's axes from the last joint frame's: [x y z] <- [x y z] R_tool.
template <typename S>
WIIARM_HOT_INLINE void rotateTool(const FixedFrame& f, S* x, S* y, S* z) {
#pragma GCC unroll 3
  for (int k = 0; k < 3; ++k) {
    const S a = x[k], b = y[k], c = z[k];
    x[k] = a * S(f.R[0][0]) + b * S(f.R[1][0]) + c * S(f.R[2][0]);
    y[k] = a * S(f.R[0][1]) + b * S(f.R[1][1]) + c * S(f.R[2][1]);
    z[k] = a * S(f.R[0][2]) + b * S(f.R[1][2]) + c * S(f.R[2][2]);
  }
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
// sees the last joint frame. All of it is in frame 0 of the rows: the base
// transform (Chain::base) and the tool rotation are applied by the callers
// to what they keep, after the pass, so that the pass itself -- whose first
// joint folds to a few operations from the identity start -- is the same
// code for every arm. Both are inlined into the unrolled loop: what they do not store costs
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
  S x[3], y[3], z[3];  // tool frame axes (the last joint frame's, turned by the tool rotation)
  S tool[3];       // tool point
};

// Everything of a ChainPose from frame 0 of the rows into the base frame.
// A rigid transform keeps lengths and angles, so the Jacobian built from the
// moved axes, origins and tool point is the moved Jacobian.
template <int N, typename S>
WIIARM_HOT_INLINE void poseToBase(const FixedFrame& base, ChainPose<N, S>& cp) {
  for (int i = 0; i < N; ++i) {
    toBase<S>(base, cp.axis[i], false);
    toBase<S>(base, cp.origin[i], true);
  }
  toBase<S>(base, cp.x, false);
  toBase<S>(base, cp.y, false);
  toBase<S>(base, cp.z, false);
  toBase<S>(base, cp.tool, true);
}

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
  if (chain.tool_rotation.moved) rotateTool<S>(chain.tool_rotation, out.x, out.y, out.z);
  if (chain.base.moved) poseToBase<N, S>(chain.base, out);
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
  if (chain.base.moved) {
    // Axes, origins and the tool point into the base frame first, then the
    // Jacobian from them: the same operations in the same order as
    // chainPose(), so the position and pose paths give the same bits.
    for (int i = 0; jac != nullptr && i < N; ++i) {
      toBase<S>(chain.base, axis[i], false);
      toBase<S>(chain.base, origin[i], true);
    }
    toBase<S>(chain.base, p_out.data(), true);
  }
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
          cp.x[k] = x[k], cp.y[k] = y[k], cp.z[k] = z[k];
        }
      });
  if (chain.tool_rotation.moved) rotateTool<S>(chain.tool_rotation, cp.x, cp.y, cp.z);
  if (chain.base.moved) {
    poseToBase<N, S>(chain.base, cp);
    for (int i = 0; frames != nullptr && i < N; ++i) {
      toBase<S>(chain.base, frames[i].p.data(), true);
      for (int c = 0; c < 3; ++c) {
        S col[3] = {frames[i].R(0, c), frames[i].R(1, c), frames[i].R(2, c)};
        toBase<S>(chain.base, col, false);
        for (int k = 0; k < 3; ++k) frames[i].R(k, c) = col[k];
      }
    }
  }
  for (int k = 0; k < 3; ++k) {
    tool.p[k] = cp.tool[k];
    tool.R(k, 0) = cp.x[k];
    tool.R(k, 1) = cp.y[k];
    tool.R(k, 2) = cp.z[k];
  }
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
