// The solver's one-reduction sine and cosine (sin_cos.h) against libm in
// double: within 1.2e-7 of the exact value everywhere (one ulp of 1: what
// the chain's products can see) and within 2 ulp of it away from the zeros,
// over the joint angles an arm reaches and ten turns beyond, the quadrant signs right on both sides of every
// multiple of pi/2, and the large or non-finite arguments libm's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "wiiarm/sin_cos.h"

namespace wiiarm {
namespace {

// |got - exact| in units of the float spacing at the exact value (at least
// the smallest normal's, so zeros are judged in absolute terms).
double ulpError(float got, double exact) {
  const float e = static_cast<float>(std::fabs(exact));
  const float spacing = std::fmax(std::nextafter(e, 2.f) - e, std::numeric_limits<float>::min());
  return std::fabs(static_cast<double>(got) - exact) / spacing;
}

TEST(SinCos, WithinTwoUlpOverAWideRange) {
  double worst = 0.0, worst_abs = 0.0;
  uint32_t x = 2463534242u;
  for (int i = 0; i < 400000; ++i) {
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
    const float a = (static_cast<float>(x) / 4294967296.f - 0.5f) * (i < 200000 ? 8.f : 127.f);
    float s, c;
    sinCos(a, s, c);
    const double es = std::sin(double(a)), ec = std::cos(double(a));
    worst_abs = std::fmax(worst_abs, std::fmax(std::fabs(s - es), std::fabs(c - ec)));
    if (std::fabs(es) > 1e-3) worst = std::fmax(worst, ulpError(s, es));
    if (std::fabs(ec) > 1e-3) worst = std::fmax(worst, ulpError(c, ec));
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_LE(worst_abs, 1.2e-7);
}

TEST(SinCos, QuadrantsAroundEveryMultipleOfHalfPi) {
  for (int k = -40; k <= 40; ++k) {
    const float centre = static_cast<float>(k * 1.5707963267948966);
    for (float d : {-1e-3f, -1e-6f, 0.f, 1e-6f, 1e-3f}) {
      const float a = centre + d;
      float s, c;
      sinCos(a, s, c);
      EXPECT_NEAR(s, std::sin(double(a)), 2e-7) << a;
      EXPECT_NEAR(c, std::cos(double(a)), 2e-7) << a;
    }
  }
}

TEST(SinCos, ExactAtZeroAndLibmBeyondTheReduction) {
  float s, c;
  sinCos(0.f, s, c);
  EXPECT_EQ(s, 0.f);
  EXPECT_EQ(c, 1.f);
  for (float a : {64.f, -70.f, 3e4f, -1e9f, 3e38f}) {
    sinCos(a, s, c);
    EXPECT_EQ(s, std::sin(a));
    EXPECT_EQ(c, std::cos(a));
  }
  sinCos(std::numeric_limits<float>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

}  // namespace
}  // namespace wiiarm
