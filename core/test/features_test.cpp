#include "rehab/core/features.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rehab {
namespace {

constexpr double kTwoPi = 6.283185307179586;

TEST(Features, MinMaxAndPhaseOfASine) {
  std::vector<double> v(100);
  std::vector<unsigned char> ok(100, 1);
  for (int i = 0; i < 100; ++i)
    v[i] = 5.0 + 10.0 * std::sin(kTwoPi * i / 100.0);  // peak at 0.25, trough 0.75
  const MinMax mm = smoothed_min_max({v.data(), ok.data(), v.size()}, 5);
  EXPECT_NEAR(mm.max_value, 15.0, 0.05);  // a 5-sample average shaves a little off a 100-sample sine
  EXPECT_NEAR(mm.min_value, -5.0, 0.05);
  EXPECT_NEAR(mm.max_phase, 0.25, 0.011);
  EXPECT_NEAR(mm.min_phase, 0.75, 0.011);
}

TEST(Features, UnusableSamplesAndWigglesDoNotBecomeFeatures) {
  std::vector<double> v(100);
  std::vector<unsigned char> ok(100, 1);
  for (int i = 0; i < 100; ++i) v[i] = 10.0 * std::sin(kTwoPi * i / 100.0);
  v[40] = 80.0;  // a spike the rate gate flagged
  ok[40] = 0;
  v[60] += 1.0;  // a small wiggle it let through
  const MinMax mm = smoothed_min_max({v.data(), ok.data(), v.size()}, 5);
  EXPECT_NEAR(mm.max_value, 10.0, 0.1);
  EXPECT_NEAR(mm.max_phase, 0.25, 0.02);
}

TEST(Features, PaperOrderOfArmAndLegVectors) {
  const MinMax a{-30, 0.7, 10, 0.2}, b{20, 0.5, 40, 0.1};
  const Extremes arm = arm_features(a, b);
  EXPECT_EQ(arm.value, Eigen::Vector4d(-30, 10, 20, 40));  // shoulder trough, peak, elbow trough, peak
  const Extremes leg = leg_features(a, b);
  EXPECT_EQ(leg.value, Eigen::Vector4d(-30, 10, 40, 20));  // hip trough, peak, knee PEAK, knee TROUGH
  EXPECT_EQ(leg.phase, Eigen::Vector4d(0.7, 0.2, 0.1, 0.5));
}

TEST(Features, TimeNormaliseResamplesAndRefusesGaps) {
  std::vector<double> v(50);
  for (int i = 0; i < 50; ++i) v[i] = i;
  Eigen::VectorXd out;
  ASSERT_TRUE(time_normalise(v.data(), v.size(), 100, out));
  EXPECT_DOUBLE_EQ(out[0], 0.0);
  EXPECT_DOUBLE_EQ(out[50], 25.0);
  v[10] = std::nan("");
  EXPECT_FALSE(time_normalise(v.data(), v.size(), 100, out));
}

}  // namespace
}  // namespace rehab
