// Tilt estimator: filter time constant, dead zone/ramp/saturation, rest
// pose, axis signs, missing or garbage data.
#include <gtest/gtest.h>

#include <cmath>

#include "input_rig.h"
#include "wiiarm/tilt_estimator.h"

namespace wiiarm {
namespace {

TiltEstimator makeTilt(float fc_hz, float dead = 6.f, float full = 35.f) {
  TiltConfig c{};
  c.filter_hz = fc_hz;
  c.deadzone_deg = dead;
  c.full_deg = full;
  TiltEstimator t;
  t.configure(c);
  return t;
}

// After one time constant tau = 1/(2 pi fc) a first-order low pass has
// covered 1 - 1/e = 63.2 % of a step, whatever the tick dt.
void expectTimeConstant(float fc, float dt) {
  TiltEstimator t = makeTilt(fc);
  const int16_t flat[3] = {0, 0, 100};
  const int16_t step[3] = {0, -100, 100};
  t.update(flat, true, dt);
  const float tau = 1.f / (2.f * 3.14159265f * fc);
  const int n = int(std::lround(tau / dt));
  for (int i = 0; i < n; ++i) t.update(step, true, dt);
  const float frac = -t.gravity()[1] / 100.f;
  EXPECT_NEAR(frac, 1.f - std::exp(-float(n) * dt / tau), 1e-3f) << "fc " << fc << " dt " << dt;
  EXPECT_NEAR(frac, 0.632f, 0.02f) << "fc " << fc << " dt " << dt;
  for (int i = 0; i < 4 * n; ++i) t.update(step, true, dt);
  EXPECT_NEAR(-t.gravity()[1] / 100.f, 1.f, 0.01f);
}

TEST(Tilt, StepResponseTimeConstantMatchesCutoff) {
  expectTimeConstant(4.f, 0.001f);
  expectTimeConstant(4.f, 0.002f);
  expectTimeConstant(1.f, 0.01f);
  expectTimeConstant(0.5f, 0.01f);
}

TEST(Tilt, ZeroCutoffIsUnfiltered) {
  TiltEstimator t = makeTilt(0.f);
  const int16_t flat[3] = {0, 0, 100};
  const int16_t step[3] = {0, -100, 100};
  t.update(flat, true, 0.01f);
  t.update(step, true, 0.01f);
  EXPECT_FLOAT_EQ(t.gravity()[1], -100.f);
}

TEST(Tilt, ShapeDeadZoneRampSaturation) {
  const float dz = 6.f, full = 35.f;
  EXPECT_EQ(TiltEstimator::shape(0.f, dz, full), 0.f);
  EXPECT_EQ(TiltEstimator::shape(5.9f, dz, full), 0.f);
  EXPECT_EQ(TiltEstimator::shape(-6.f, dz, full), 0.f);
  // Continuous at the edge: just past it the command is just above 0.
  EXPECT_GT(TiltEstimator::shape(6.01f, dz, full), 0.f);
  EXPECT_LT(TiltEstimator::shape(6.01f, dz, full), 0.001f);
  EXPECT_NEAR(TiltEstimator::shape(20.5f, dz, full), 0.5f, 1e-5f);
  EXPECT_NEAR(TiltEstimator::shape(-20.5f, dz, full), -0.5f, 1e-5f);
  EXPECT_FLOAT_EQ(TiltEstimator::shape(35.f, dz, full), 1.f);
  EXPECT_FLOAT_EQ(TiltEstimator::shape(80.f, dz, full), 1.f);
  EXPECT_FLOAT_EQ(TiltEstimator::shape(-179.f, dz, full), -1.f);
  EXPECT_EQ(TiltEstimator::shape(NAN, dz, full), 0.f);
}

TEST(Tilt, SignsFollowTheDocumentedConvention) {
  TiltEstimator t = makeTilt(0.f);
  int16_t a[3];
  test::tiltCounts(0.f, 0.f, a);
  t.update(a, true, 0.01f);  // rest pose: flat
  test::tiltCounts(20.f, 0.f, a);
  ASSERT_EQ(a[1], -36);  // nose up reads negative y (the assumption in tilt_estimator.h)
  t.update(a, true, 0.01f);
  EXPECT_NEAR(t.command().pitch_deg, 20.f, 0.5f);
  EXPECT_GT(t.command().pitch, 0.f);
  EXPECT_EQ(t.command().roll, 0.f);
  test::tiltCounts(0.f, 20.f, a);
  ASSERT_EQ(a[0], -36);  // left side down reads negative x
  t.update(a, true, 0.01f);
  EXPECT_NEAR(t.command().roll_deg, 20.f, 0.5f);
  EXPECT_GT(t.command().roll, 0.f);
  EXPECT_EQ(t.command().pitch, 0.f);
}

TEST(Tilt, InvertFlagsFlipEachAxis) {
  TiltConfig c{};
  c.filter_hz = 0.f;
  c.invert_pitch = true;
  TiltEstimator t;
  t.configure(c);
  int16_t a[3];
  test::tiltCounts(0.f, 0.f, a);
  t.update(a, true, 0.01f);
  test::tiltCounts(20.f, 20.f, a);
  t.update(a, true, 0.01f);
  EXPECT_LT(t.command().pitch, 0.f);
  EXPECT_GT(t.command().roll, 0.f);
  c.invert_pitch = false;
  c.invert_roll = true;
  t.configure(c);  // an invert change also takes a new rest pose
  test::tiltCounts(0.f, 0.f, a);
  t.update(a, true, 0.01f);
  test::tiltCounts(20.f, 20.f, a);
  t.update(a, true, 0.01f);
  EXPECT_GT(t.command().pitch, 0.f);
  EXPECT_LT(t.command().roll, 0.f);
}

TEST(Tilt, RestPoseIsTheNeutral) {
  TiltEstimator t = makeTilt(0.f);
  int16_t a[3];
  test::tiltCounts(25.f, -15.f, a);  // the operator's natural grip, not flat
  t.update(a, true, 0.01f);          // first sample becomes the rest pose
  EXPECT_TRUE(t.command().valid);
  EXPECT_EQ(t.command().pitch, 0.f);
  EXPECT_EQ(t.command().roll, 0.f);
  test::tiltCounts(25.f + 36.f, -15.f, a);  // 36 deg past rest: full speed
  t.update(a, true, 0.01f);
  EXPECT_NEAR(t.command().pitch_deg, 36.f, 0.6f);
  EXPECT_FLOAT_EQ(t.command().pitch, 1.f);
  t.captureRest();  // re-center here: command back to 0 at once
  EXPECT_EQ(t.command().pitch, 0.f);
  test::tiltCounts(25.f, -15.f, a);  // back to the old grip is now "nose down"
  t.update(a, true, 0.01f);
  EXPECT_FLOAT_EQ(t.command().pitch, -1.f);
}

TEST(Tilt, NoAccelGivesZeroAndInvalid) {
  TiltEstimator t = makeTilt(4.f);
  int16_t a[3];
  test::tiltCounts(0.f, 0.f, a);
  t.update(a, true, 0.01f);
  test::tiltCounts(60.f, 60.f, a);
  for (int i = 0; i < 50; ++i) t.update(a, true, 0.01f);
  ASSERT_NE(t.command().pitch, 0.f);
  t.update(a, false, 0.01f);
  EXPECT_FALSE(t.command().valid);
  EXPECT_EQ(t.command().pitch, 0.f);
  EXPECT_EQ(t.command().roll, 0.f);
  // Data back: a fresh start, the first sample is the new rest pose.
  t.update(a, true, 0.01f);
  EXPECT_TRUE(t.command().valid);
  EXPECT_EQ(t.command().pitch, 0.f);
}

TEST(Tilt, GarbageStaysFiniteAndZeroVectorIsInvalid) {
  TiltEstimator t = makeTilt(4.f);
  const int16_t zero[3] = {0, 0, 0};
  t.update(zero, true, 0.01f);
  EXPECT_FALSE(t.command().valid);  // free fall: no direction of gravity
  EXPECT_EQ(t.command().pitch, 0.f);
  const int16_t extremes[][3] = {{32767, -32768, 32767}, {-32768, -32768, -32768}, {0, 0, -100},
                                 {511, -512, 0}, {1, 1, 1}};
  for (int k = 0; k < 200; ++k) {
    t.update(extremes[k % 5], true, (k % 7 == 0) ? NAN : 0.01f);
    EXPECT_TRUE(std::isfinite(t.command().pitch));
    EXPECT_TRUE(std::isfinite(t.command().roll));
    EXPECT_LE(std::fabs(t.command().pitch), 1.f);
    EXPECT_LE(std::fabs(t.command().roll), 1.f);
  }
}

TEST(Tilt, UpsideDownRestDoesNotWrapToFullSpeed) {
  TiltEstimator t = makeTilt(0.f);
  const int16_t upside[3] = {0, 1, -100};  // pitch ~ +-180: at the seam
  t.update(upside, true, 0.01f);
  const int16_t other[3] = {0, -1, -100};  // a hair across the seam
  t.update(other, true, 0.01f);
  EXPECT_EQ(t.command().pitch, 0.f);
  EXPECT_LT(std::fabs(t.command().pitch_deg), 2.f);
}

}  // namespace
}  // namespace wiiarm
