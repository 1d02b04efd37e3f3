#include "rehab/core/evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rehab {
namespace {

TEST(MeanCi95, StudentIntervalAroundTheMean) {
  // n = 4, mean 2.5, sample sd sqrt(5/3), t(3) = 3.182: half-width 3.182 * sd / 2.
  const MeanCi ci = mean_ci95({1.0, 2.0, 3.0, 4.0});
  EXPECT_EQ(ci.count, 4u);
  EXPECT_DOUBLE_EQ(ci.mean, 2.5);
  const double half = 3.182 * std::sqrt(5.0 / 3.0) / 2.0;
  EXPECT_NEAR(ci.low, 2.5 - half, 1e-12);
  EXPECT_NEAR(ci.high, 2.5 + half, 1e-12);
}

TEST(MeanCi95, LargeSamplesUseTheNormalQuantile) {
  std::vector<double> v;
  for (int i = 0; i < 100; ++i) v.push_back(i % 2 == 0 ? -1.0 : 1.0);
  const MeanCi ci = mean_ci95(v);
  const double sd = std::sqrt(100.0 / 99.0);
  EXPECT_NEAR(ci.high, 1.96 * sd / 10.0, 1e-12);
}

TEST(MeanCi95, NonFiniteValuesAreLeftOutAndOneValueHasNoInterval) {
  const MeanCi ci = mean_ci95({std::nan(""), 3.0, INFINITY});
  EXPECT_EQ(ci.count, 1u);
  EXPECT_EQ(ci.mean, 3.0);
  EXPECT_TRUE(std::isnan(ci.low));
  EXPECT_TRUE(std::isnan(ci.high));
  EXPECT_EQ(mean_ci95({}).count, 0u);
}

}  // namespace
}  // namespace rehab
