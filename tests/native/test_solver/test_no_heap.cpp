// "No heap allocation anywhere in a step": proven twice, by Eigen's own
// runtime check (EIGEN_RUNTIME_NO_MALLOC, set for the native env) and by
// counting every global operator new while steps run.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "solver_test_support.h"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace wiiarm;
using namespace wiiarm::testing;

TEST(NoHeap, StepAllocatesNothing) {
#ifndef EIGEN_RUNTIME_NO_MALLOC
  FAIL() << "the native env must define EIGEN_RUNTIME_NO_MALLOC";
#endif
  std::mt19937 rng(1);
  for (const ArmDescriptor* a : kAllArms) {
    ArmSolver s(*a);
    IkParams prm = defaultIkParams(*a, 0.01f);
    prm.lambda_max = 0.1f;  // include the adaptive-damping eigen solve
    JointArray q = homeQ(*a);
    std::normal_distribution<float> n(0.f, 1.f);
    float targets[64][3];
    for (auto& t : targets)
      for (float& v : t) v = n(rng);

    const long before = g_allocations.load();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int k = 0; k < 1000; ++k) {
      s.engine().step(q, targets[k % 64], prm);
      float p[3], J[3 * kMaxJoints];
      s.engine().forward(q, p, J);
      // The pose task, with its 5x5 eigen solve (adaptive damping) and the
      // opposite-axis branch, and the full forward kinematics.
      s.engine().stepPose(q, targets[k % 64], targets[(k + 1) % 64], prm);
      Frame tool, frames[kMaxJoints];
      float J6[6 * kMaxJoints];
      s.engine().forwardFrames(q, tool, frames, J6);
      const float opposite[3] = {-tool.R[0][2], -tool.R[1][2], -tool.R[2][2]};
      s.engine().stepPose(q, targets[k % 64], opposite, prm);
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(g_allocations.load(), before) << a->name;
  }
}

TEST(NoHeap, CounterSeesAllocations) {
  // The counter itself works (otherwise the test above could not fail).
  const long before = g_allocations.load();
  // Direct calls: a new-expression pair may legally be elided by the compiler.
  void* v = ::operator new(16);
  ::operator delete(v);
  EXPECT_EQ(g_allocations.load(), before + 1);
}

TEST(SolverState, FitsInOneKibibyte) {
  EXPECT_LT(sizeof(WdlsSolver<4>), 1024u);
  EXPECT_LT(sizeof(WdlsSolver<5>), 1024u);
  EXPECT_LT(sizeof(WdlsSolver<6>), 1024u);
  EXPECT_LT(sizeof(ArmSolver), 1024u);
}
