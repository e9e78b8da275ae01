// One weighted damped least squares step for a position-only task
// (SPEC section 2, eqs. 3.14 and 3.24):
//
//   dq = W^-1 J^T (J W^-1 J^T + lambda^2 I3)^-1 dX
//
// with Chan-Dubey direction-aware weights, a clamp of the target distance,
// optional adaptive damping and per-joint step limits, and a final clamp
// that makes the limits a guarantee. Compile-time N, float, fixed-size Eigen:
// nothing here touches the heap.
#pragma once

#include <cmath>

#include "wiiarm/eigen_compat.h"
#include "wiiarm/ik_engine.h"
#include "wiiarm/joint_limit_weights.h"
#include "wiiarm/mdh_kinematics.h"

namespace wiiarm {

template <int N>
class WdlsSolver final : public IkEngine {
  static_assert(N >= 1 && N <= kMaxJoints, "joint count out of range");

 public:
  explicit WdlsSolver(const Chain<N>& chain) : chain_(chain) { reset(); }
  WdlsSolver() { reset(); }

  void setChain(const Chain<N>& chain) {
    chain_ = chain;
    reset();
  }
  const Chain<N>& chain() const { return chain_; }

  int joints() const override { return N; }

  void reset() override {
    prev_grad_.fill(0.f);
    last_winv_.fill(1.f);
  }

  SolverHistory history() const override {
    SolverHistory h;
    for (int i = 0; i < N; ++i) {
      h.prev_grad[i] = prev_grad_[i];
      h.last_winv[i] = last_winv_[i];
    }
    return h;
  }

  void setHistory(const SolverHistory& h) override {
    for (int i = 0; i < N; ++i) {
      prev_grad_[i] = h.prev_grad[i];
      last_winv_[i] = h.last_winv[i];
    }
  }

  // W^-1 of the last accepted step (diagnostics and tests).
  const std::array<float, N>& lastInverseWeights() const { return last_winv_; }

  void forward(const JointArray& q, float p[3], float* jac = nullptr) const override {
    Vec3 pos;
    Jacobian<N> J;
    forwardKinematics<N>(chain_, toVec(q), pos, jac ? &J : nullptr);
    for (int r = 0; r < 3; ++r) p[r] = pos[r];
    if (jac) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < N; ++c) jac[r * N + c] = J(r, c);
    }
  }

  StepReport step(JointArray& q, const float target[3], const IkParams& prm) override {
    StepReport rep;
    if (!inputsValid(q, target, prm)) {
      rep.flags |= kRejectedInput;
      return rep;
    }
    // Work on a clamped copy: a q outside its limits would flip the sign of
    // the limit gradient and the weights would push the wrong way. The same
    // pass forms W^-1 (W is diagonal); inactive joints get 0: exactly no motion.
    VecN<N> qv;
    VecN<N> winv;
    std::array<float, N> grad{};
    for (int i = 0; i < N; ++i) {
      float qi = q[i];
      const bool active = (prm.active_mask >> i) & 1u;
      float wi = active ? 1.f : 0.f;
      if (prm.limits.limited[i]) {
        const float lo = prm.limits.min[i], hi = prm.limits.max[i];
        qi = qi < lo ? lo : (qi > hi ? hi : qi);
        grad[i] = limitGradientMagnitude(qi, lo, hi);
        if (active) wi = inverseLimitWeight(grad[i], prev_grad_[i]);
      }
      qv[i] = qi;
      winv[i] = wi;
    }

    Vec3 x;
    Jacobian<N> J;
    forwardKinematics<N>(chain_, qv, x, &J);

    Vec3 dx = Vec3(target[0], target[1], target[2]) - x;
    float dist = dx.norm();
    if (prm.max_target_distance > 0.f && dist > prm.max_target_distance) {
      dx *= prm.max_target_distance / dist;
      dist = prm.max_target_distance;
      rep.flags |= kTargetClamped;
    }
    rep.error = dist;

    // A = J W^-1 J^T: symmetric, so only its 6 distinct entries are formed
    // (half the multiplications of the general product on this hot path).
    Jacobian<N> WJ;  // J W^-1, column i scaled by w_i^-1
    for (int i = 0; i < N; ++i) WJ.col(i) = J.col(i) * winv[i];
    Mat3 A;
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) A(r, c) = A(c, r) = WJ.row(r).dot(J.row(c));
    float lambda2 = prm.lambda * prm.lambda;
    if (prm.lambda_max > 0.f && prm.sigma_threshold > 0.f) {
      // Chiaverini-style: raise damping as the smallest singular value of
      // J W^-1/2 falls below the threshold. computeDirect: closed form, no heap.
      Eigen::SelfAdjointEigenSolver<Mat3> eig;
      eig.computeDirect(A, Eigen::EigenvaluesOnly);
      const float smin = std::sqrt(std::fmax(eig.eigenvalues()[0], 0.f));
      if (smin < prm.sigma_threshold) {
        const float r = smin / prm.sigma_threshold;
        lambda2 += (1.f - r * r) * prm.lambda_max * prm.lambda_max;
        rep.flags |= kDampingRaised;
      }
    }
    rep.lambda_used = (rep.flags & kDampingRaised) ? std::sqrt(lambda2) : prm.lambda;
    A.diagonal().array() += lambda2;

    const Vec3 y = solveSymmetric3(A, dx);
    VecN<N> dq = WJ.transpose() * y;

    // Per-joint speed limits: scale the whole step so its direction is kept.
    float scale = 1.f;
    for (int i = 0; i < N; ++i) {
      if (prm.max_step[i] > 0.f) {
        const float s = std::fabs(dq[i]) / prm.max_step[i];
        if (s > scale) scale = s;
      }
    }
    if (scale > 1.f) {
      dq /= scale;
      rep.flags |= kStepLimited;
    }

    // Integrate, then the final clamp that turns the asymptotic weights into
    // a guarantee.
    VecN<N> qn = qv + dq;
    uint8_t limit_mask = 0;
    for (int i = 0; i < N; ++i) {
      if (!prm.limits.limited[i]) continue;
      const float lo = prm.limits.min[i], hi = prm.limits.max[i];
      if (qn[i] <= lo) qn[i] = lo, limit_mask |= static_cast<uint8_t>(1u << i);
      if (qn[i] >= hi) qn[i] = hi, limit_mask |= static_cast<uint8_t>(1u << i);
    }
    if (!qn.allFinite()) {  // a degenerate solve; never let it out
      rep.flags |= kRejectedInput;
      return rep;
    }

    for (int i = 0; i < N; ++i) {
      prev_grad_[i] = grad[i];
      last_winv_[i] = winv[i];
      q[i] = qn[i];
    }
    rep.limit_mask = limit_mask;
    if (rep.limit_mask) rep.flags |= kAtLimit;
    return rep;
  }

 private:
  // A y = b for the symmetric positive definite A = J W^-1 J^T + lambda^2 I
  // by cofactors: one division, no pivoting needed since det(A) >= lambda^6.
  // A non-finite result is caught by the caller's final check.
  static Vec3 solveSymmetric3(const Mat3& A, const Vec3& b) {
    const float a00 = A(0, 0), a01 = A(0, 1), a02 = A(0, 2);
    const float a11 = A(1, 1), a12 = A(1, 2), a22 = A(2, 2);
    const float c00 = a11 * a22 - a12 * a12;
    const float c01 = a02 * a12 - a01 * a22;
    const float c02 = a01 * a12 - a02 * a11;
    const float c11 = a00 * a22 - a02 * a02;
    const float c12 = a01 * a02 - a00 * a12;
    const float c22 = a00 * a11 - a01 * a01;
    const float inv_det = 1.f / (a00 * c00 + a01 * c01 + a02 * c02);
    return Vec3(c00 * b[0] + c01 * b[1] + c02 * b[2],
                c01 * b[0] + c11 * b[1] + c12 * b[2],
                c02 * b[0] + c12 * b[1] + c22 * b[2]) * inv_det;
  }

  static VecN<N> toVec(const JointArray& q) {
    VecN<N> v;
    for (int i = 0; i < N; ++i) v[i] = q[i];
    return v;
  }

  static bool inputsValid(const JointArray& q, const float target[3], const IkParams& p) {
    for (int r = 0; r < 3; ++r)
      if (!std::isfinite(target[r])) return false;
    if (!(std::isfinite(p.lambda) && p.lambda > 0.f)) return false;
    if (!std::isfinite(p.lambda_max) || !std::isfinite(p.max_target_distance)) return false;
    for (int i = 0; i < N; ++i) {
      if (!std::isfinite(q[i]) || !std::isfinite(p.max_step[i])) return false;
      if (p.limits.limited[i] && !(p.limits.min[i] < p.limits.max[i])) return false;
    }
    return true;
  }

  Chain<N> chain_{};
  std::array<float, N> prev_grad_{};
  std::array<float, N> last_winv_{};
};

}  // namespace wiiarm
