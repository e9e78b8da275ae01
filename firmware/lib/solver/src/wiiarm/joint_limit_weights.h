// Direction-aware joint-limit weights of Chan & Dubey (1995), the thesis'
// eqs. 3.16-3.20 (with its erratum fixed: it prints (qmax - qmax)^2 for
// (qmax - qmin)^2).
//
//   dH/dq_i = (qmax-qmin)^2 (2 q_i - qmax - qmin) / (4 (qmax-q_i)^2 (q_i-qmin)^2)
//   w_i = 1 + |dH/dq_i|  if |dH/dq_i| grew since the last step, else 1.
//
// The solver needs w^-1, so that is what is returned: 1/(1+|g|) tends to 0 at a
// limit instead of overflowing.
#pragma once

#include <cmath>

namespace wiiarm {

// |dH/dq| for one joint. q is assumed inside [qmin, qmax]; the distance to a
// limit is floored at a tiny fraction of the range so that a joint sitting
// exactly on its limit (after the solver's final clamp) gives a very large,
// finite gradient rather than inf.
inline float limitGradientMagnitude(float q, float qmin, float qmax) {
  const float range = qmax - qmin;
  const float floor_dist = 1e-6f * range;
  float to_max = qmax - q, to_min = q - qmin;
  if (to_max < floor_dist) to_max = floor_dist;
  if (to_min < floor_dist) to_min = floor_dist;
  const float num = range * range * std::fabs(2.f * q - qmax - qmin);
  const float den = 4.f * to_max * to_max * to_min * to_min;
  const float g = num / den;
  return std::isfinite(g) ? g : 3.0e38f;
}

// Inverse weight from this step's and the previous step's gradient magnitude.
// Moving away from a limit (gradient not growing) is not penalised.
inline float inverseLimitWeight(float grad_now, float grad_prev) {
  return grad_now > grad_prev ? 1.f / (1.f + grad_now) : 1.f;
}

}  // namespace wiiarm
