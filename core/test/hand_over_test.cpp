// The hand-over blend: a planted 40 deg jump between two curves becomes motion continuous in value and slope.
#include "rehab/core/hand_over.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rehab {
namespace {

constexpr double kTwoPi = 6.283185307179586;

TEST(HandOverWeight, GoesFromOneToZeroWithZeroSlopeAtBothEnds) {
  EXPECT_EQ(hand_over_weight(-1.0), 1.0);
  EXPECT_EQ(hand_over_weight(0.0), 1.0);
  EXPECT_EQ(hand_over_weight(1.0), 0.0);
  EXPECT_EQ(hand_over_weight(2.0), 0.0);
  EXPECT_EQ(hand_over_weight(std::nan("")), 1.0);
  EXPECT_NEAR(hand_over_weight(0.5), 0.5, 1e-12);
  const double h = 1e-6;
  EXPECT_NEAR((hand_over_weight(h) - 1.0) / h, 0.0, 1e-6);
  EXPECT_NEAR(hand_over_weight(1.0 - h) / h, 0.0, 1e-6);
  for (double u = 0.0; u < 1.0; u += 0.01) EXPECT_GE(hand_over_weight(u), hand_over_weight(u + 0.01));
}

TEST(HandOverBlend, IsTheOldValueAtTheStartAndTheNewOneAfterTau) {
  EXPECT_EQ(hand_over_blend(10.0, 50.0, 1.0, 1.0, 0.2), 50.0);
  EXPECT_NEAR(hand_over_blend(10.0, 50.0, 1.2, 1.0, 0.2), 10.0, 1e-9);
  EXPECT_NEAR(hand_over_blend(10.0, 50.0, 1.1, 1.0, 0.2), 30.0, 1e-12);
  EXPECT_EQ(hand_over_blend(10.0, 50.0, 1.0, 1.0, 0.0), 10.0);  // tau 0: off
  EXPECT_EQ(carried_on(5.0, 100.0, 1.0, 1.25), 30.0);
}

// The played output of a hand-over at t0 from `old_curve` (played until t0, then continued) to `new_curve`,
// sampled at 100 Hz.
std::vector<double> played(double (*old_curve)(double), double (*new_curve)(double), double t0, double tau,
                           bool carry_value_and_slope) {
  constexpr double dt = 0.01;
  std::vector<double> out;
  double last = 0.0, slope = 0.0, t_last = 0.0;
  for (int i = 0; i < 300; ++i) {
    const double t = i * dt;
    if (t < t0 - 1e-9) {
      out.push_back(old_curve(t));
      slope = i > 0 ? (out.back() - last) / dt : 0.0;
      last = out.back();
      t_last = t;
      continue;
    }
    const double old_value = carry_value_and_slope ? carried_on(last, slope, t_last, t) : old_curve(t);
    out.push_back(hand_over_blend(new_curve(t), old_value, t, t0, tau));
  }
  return out;
}

double old_hip(double t) { return 20.0 + 25.0 * std::sin(kTwoPi * t); }
double new_hip(double t) { return -30.0 + 20.0 * std::sin(kTwoPi * (t + 0.1)); }  // 38 deg below at t0

void expect_continuous(const std::vector<double>& v, double max_step, double max_step_change) {
  for (std::size_t i = 1; i < v.size(); ++i) EXPECT_LE(std::abs(v[i] - v[i - 1]), max_step) << "sample " << i;
  for (std::size_t i = 2; i < v.size(); ++i)
    EXPECT_LE(std::abs((v[i] - v[i - 1]) - (v[i - 1] - v[i - 2])), max_step_change) << "sample " << i;
}

TEST(HandOverBlend, APlantedJumpBecomesMotionContinuousInValueAndSlope) {
  const double t0 = 1.0, tau = 0.2;
  ASSERT_GT(std::abs(old_hip(t0) - new_hip(t0)), 35.0);
  // Without the blend: one 40 deg step.
  const std::vector<double> raw = played(old_hip, new_hip, t0, 0.0, false);
  EXPECT_GT(std::abs(raw[100] - raw[99]), 35.0);
  for (bool carry : {false, true}) {
    const std::vector<double> v = played(old_hip, new_hip, t0, tau, carry);
    // Value: the first sample of the hand-over is the old curve continued; after tau, the new curve.
    EXPECT_NEAR(v[100], carry ? old_hip(0.99) + (old_hip(0.99) - old_hip(0.98)) : old_hip(t0), 1e-9);
    for (int i = 121; i < 300; ++i) EXPECT_EQ(v[static_cast<std::size_t>(i)], new_hip(i * 0.01));
    // Slope: the step into the hand-over equals the step before it (the old slope carried), and the step out
    // of it the new curve's; in between the steps change by a bounded amount (the 40 deg spread over tau).
    // Without the blend a single step is 40 deg; here every step stays within 40 / tau x 1.875 (the weight's
    // largest slope) x dt plus the curves' own, and the step changes at most a few deg per sample.
    expect_continuous(v, 6.0, 1.2);
    EXPECT_NEAR(v[101] - v[100], v[100] - v[99], 0.1);
    EXPECT_NEAR(v[122] - v[121], new_hip(1.22) - new_hip(1.21), 1e-9);
  }
}

}  // namespace
}  // namespace rehab
