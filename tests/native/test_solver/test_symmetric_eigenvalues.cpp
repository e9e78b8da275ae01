// Jacobi eigenvalues of the pose task's 5x5 matrix (adaptive damping):
// against Eigen's solver in double, on random symmetric matrices of every
// conditioning the damping sees (rank deficient by design, near singular,
// huge and tiny scales).
#include <gtest/gtest.h>

#include <random>

#include "wiiarm/symmetric_eigenvalues.h"

using namespace wiiarm;

namespace {

template <int M>
void expectLikeEigen(const Eigen::Matrix<float, M, M>& A, const char* what) {
  float ev[M];
  symmetricEigenvalues<M>(A, ev);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, M, M>> ref(A.template cast<double>(),
                                                                  Eigen::EigenvaluesOnly);
  const double scale = ref.eigenvalues().cwiseAbs().maxCoeff();
  for (int i = 0; i < M; ++i) {
    ASSERT_TRUE(std::isfinite(ev[i])) << what;
    EXPECT_NEAR(ev[i], ref.eigenvalues()[i], 2e-6 * scale + 1e-30) << what << " eigenvalue " << i;
    if (i > 0) EXPECT_LE(ev[i - 1], ev[i]) << what << ": ascending";
  }
}

// A = B B^T with B of rank r: positive semi-definite, as J W^-1 J^T is.
template <int M>
Eigen::Matrix<float, M, M> gram(std::mt19937& rng, int rank, float scale) {
  std::normal_distribution<float> g(0.f, 1.f);
  Eigen::Matrix<float, M, M> B = Eigen::Matrix<float, M, M>::Zero();
  for (int c = 0; c < rank; ++c)
    for (int r = 0; r < M; ++r) B(r, c) = g(rng) * scale;
  return B * B.transpose();
}

}  // namespace

TEST(SymmetricEigenvalues, MatchEigenOnTaskMatrices) {
  std::mt19937 rng(5);
  for (int k = 0; k < 400; ++k) {
    const int rank = 1 + k % 5;
    const float scale = std::pow(10.f, float(k % 7) - 3.f);
    expectLikeEigen<5>(gram<5>(rng, rank, scale), "gram 5x5");
    expectLikeEigen<3>(gram<3>(rng, 1 + k % 3, scale), "gram 3x3");
  }
}

TEST(SymmetricEigenvalues, DiagonalZeroAndIndefiniteMatrices) {
  Eigen::Matrix<float, 5, 5> D = Eigen::Matrix<float, 5, 5>::Zero();
  D.diagonal() << 3.f, -1.f, 0.f, 7.f, 2.f;
  expectLikeEigen<5>(D, "diagonal");
  expectLikeEigen<5>(Eigen::Matrix<float, 5, 5>::Zero(), "zero");
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (int k = 0; k < 100; ++k) {
    Eigen::Matrix<float, 5, 5> A;
    for (int r = 0; r < 5; ++r)
      for (int c = r; c < 5; ++c) A(r, c) = A(c, r) = u(rng);
    expectLikeEigen<5>(A, "indefinite");
  }
}

TEST(SymmetricEigenvalues, ReadsOnlyTheUpperTriangle) {
  std::mt19937 rng(2);
  Eigen::Matrix<float, 5, 5> A = gram<5>(rng, 5, 1.f);
  Eigen::Matrix<float, 5, 5> upper = A;
  for (int r = 1; r < 5; ++r)
    for (int c = 0; c < r; ++c) upper(r, c) = 1e9f;  // garbage below the diagonal
  float a[5], b[5];
  symmetricEigenvalues<5>(A, a);
  symmetricEigenvalues<5>(upper, b);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a[i], b[i]);
}
