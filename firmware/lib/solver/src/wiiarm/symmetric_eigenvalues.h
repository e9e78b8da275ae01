// Eigenvalues of a small symmetric matrix by cyclic Jacobi rotations, for
// the adaptive damping of the pose task (its 5x5 task matrix). Eigen's
// SelfAdjointEigenSolver for sizes without a closed form goes through a
// Householder tridiagonalisation whose blocked path references the heap
// (dynamic-size temporaries, never taken at 5x5 but linked in); Jacobi needs
// nothing but the matrix itself: fixed size, float, no heap, and accurate to
// a few ulp of the largest eigenvalue, which is all a damping threshold needs.
#pragma once

#include <cmath>

#include "wiiarm/eigen_compat.h"

namespace wiiarm {

// The M eigenvalues of the symmetric A (only its upper triangle is read),
// ascending, into out. At most kSweeps sweeps of M(M-1)/2 rotations; a 5x5
// converges in 4-6 (quadratically, once the off-diagonal part is small).
template <int M>
void symmetricEigenvalues(const Eigen::Matrix<float, M, M>& A_in, float out[M]) {
  constexpr int kSweeps = 10;
  float a[M][M];
  for (int r = 0; r < M; ++r)
    for (int c = 0; c < M; ++c) a[r][c] = r <= c ? A_in(r, c) : A_in(c, r);
  float scale = 0.f;
  for (int r = 0; r < M; ++r)
    for (int c = 0; c < M; ++c) scale += a[r][c] * a[r][c];
  const float done = 1e-14f * scale;  // off-diagonal mass that no longer moves an eigenvalue
  for (int sweep = 0; sweep < kSweeps; ++sweep) {
    float off = 0.f;
    for (int p = 0; p < M; ++p)
      for (int q = p + 1; q < M; ++q) off += a[p][q] * a[p][q];
    if (!(off > done)) break;  // also stops on NaN
    for (int p = 0; p < M; ++p) {
      for (int q = p + 1; q < M; ++q) {
        const float apq = a[p][q];
        if (apq == 0.f) continue;
        // The rotation that zeroes a[p][q]: tan(phi) = t, the smaller root
        // of t^2 + 2 theta t - 1 = 0 (Golub & Van Loan, algorithm 8.4.1).
        const float theta = (a[q][q] - a[p][p]) / (2.f * apq);
        const float at = std::fabs(theta);
        float t = at > 1e18f ? 0.5f / theta : 1.f / (at + std::sqrt(theta * theta + 1.f));
        if (theta < 0.f && !(at > 1e18f)) t = -t;
        const float c = 1.f / std::sqrt(t * t + 1.f), s = t * c;
        for (int k = 0; k < M; ++k) {  // columns p and q
          const float kp = a[k][p], kq = a[k][q];
          a[k][p] = c * kp - s * kq;
          a[k][q] = s * kp + c * kq;
        }
        for (int k = 0; k < M; ++k) {  // rows p and q
          const float pk = a[p][k], qk = a[q][k];
          a[p][k] = c * pk - s * qk;
          a[q][k] = s * pk + c * qk;
        }
      }
    }
  }
  for (int i = 0; i < M; ++i) out[i] = a[i][i];
  for (int i = 1; i < M; ++i)  // insertion sort: M is tiny
    for (int j = i; j > 0 && out[j] < out[j - 1]; --j) {
      const float tmp = out[j];
      out[j] = out[j - 1];
      out[j - 1] = tmp;
    }
}

}  // namespace wiiarm
