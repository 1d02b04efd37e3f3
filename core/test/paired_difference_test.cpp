#include "rehab/core/paired_difference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

// n cycles in `groups` trials whose difference to the reference is shift + noise of the given spread.
std::vector<Pair> planted(std::size_t n, std::size_t groups, double shift, double spread, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, spread);
  std::vector<Pair> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double reference = 5.0 + noise(rng);
    out.push_back({reference + shift + noise(rng), reference, i % groups});
  }
  return out;
}

TEST(PairedDifference, AClearImprovementIsLowerWithTheMeanInsideItsInterval) {
  const PairedDifference d = paired_difference(planted(40, 1, -1.0, 0.2));
  EXPECT_EQ(d.verdict, PairedVerdict::kLower);
  EXPECT_EQ(d.pairs, 40u);
  EXPECT_FALSE(d.by_group);
  EXPECT_NEAR(d.mean, -1.0, 0.15);
  EXPECT_LT(d.low, d.mean);
  EXPECT_GT(d.high, d.mean);
  EXPECT_LT(d.high, 0.0);
}

TEST(PairedDifference, AClearWorseningIsHigher) {
  EXPECT_EQ(paired_difference(planted(40, 1, 1.0, 0.2)).verdict, PairedVerdict::kHigher);
}

TEST(PairedDifference, NoiseWithoutShiftIsUnresolved) {
  // Six cycles, differences of both signs around a mean near zero: the interval must span zero.
  std::vector<Pair> pairs;
  for (double d : {-1.0, 1.0, -2.0, 2.0, -0.5, 0.6}) pairs.push_back({5.0 + d, 5.0, 0});
  const PairedDifference d = paired_difference(pairs);
  EXPECT_EQ(d.verdict, PairedVerdict::kUnresolved);
  EXPECT_LT(d.low, 0.0);
  EXPECT_GT(d.high, 0.0);
}

TEST(PairedDifference, TheIntervalIsThePercentileBootstrapOfTheMean) {
  // Compare with a Student interval of the same data: for 200 normal pairs the two agree closely.
  const std::vector<Pair> pairs = planted(200, 1, 0.5, 1.0);
  const PairedDifference d = paired_difference(pairs);
  double mean = 0.0, ss = 0.0;
  for (const Pair& p : pairs) mean += (p.value - p.reference) / 200.0;
  for (const Pair& p : pairs) ss += std::pow(p.value - p.reference - mean, 2);
  const double half = 1.972 * std::sqrt(ss / 199.0 / 200.0);
  EXPECT_DOUBLE_EQ(d.mean, mean);
  EXPECT_NEAR(d.low, mean - half, 0.15 * half);
  EXPECT_NEAR(d.high, mean + half, 0.15 * half);
}

TEST(PairedDifference, TheSameInputGivesTheSameIntervalAndTheSeedMatters) {
  const std::vector<Pair> pairs = planted(30, 1, 0.3, 1.0);
  const PairedDifference a = paired_difference(pairs), b = paired_difference(pairs);
  EXPECT_EQ(a.low, b.low);
  EXPECT_EQ(a.high, b.high);
  BootstrapOptions other;
  other.seed = 1;
  EXPECT_NE(paired_difference(pairs, other).low, a.low);
}

TEST(PairedDifference, SeveralTrialsAreResampledWholeSoATrialEffectWidensTheInterval) {
  // Seven trials; one trial's cycles all much worse. Resampling cycles treats its 6 cycles as 6 pieces of
  // evidence, resampling trials as one: the trial interval is wider.
  std::vector<Pair> pairs;
  for (std::size_t g = 0; g < 7; ++g)
    for (int c = 0; c < 6; ++c) pairs.push_back({g == 3 ? 9.0 + 0.01 * c : 4.0 + 0.01 * c, 5.0, g});
  const PairedDifference by_trial = paired_difference(pairs);
  BootstrapOptions cycles_only;
  cycles_only.min_groups = 100;
  const PairedDifference by_cycle = paired_difference(pairs, cycles_only);
  EXPECT_TRUE(by_trial.by_group);
  EXPECT_FALSE(by_cycle.by_group);
  EXPECT_EQ(by_trial.groups, 7u);
  EXPECT_DOUBLE_EQ(by_trial.mean, by_cycle.mean);
  EXPECT_GT(by_trial.high - by_trial.low, 1.5 * (by_cycle.high - by_cycle.low));
}

TEST(PairedDifference, NoPairsOrOneAndNonFiniteAreHandled) {
  const PairedDifference none = paired_difference({});
  EXPECT_EQ(none.verdict, PairedVerdict::kNoData);
  EXPECT_TRUE(std::isnan(none.mean));
  const PairedDifference one = paired_difference({{1.0, 2.0, 0}, {std::nan(""), 1.0, 0}, {1.0, INFINITY, 0}});
  EXPECT_EQ(one.pairs, 1u);
  EXPECT_EQ(one.mean, -1.0);
  EXPECT_EQ(one.verdict, PairedVerdict::kUnresolved);
  EXPECT_TRUE(std::isnan(one.low));
}

TEST(PairedDifference, BadOptionsAreInputErrors) {
  BootstrapOptions few;
  few.resamples = 10;
  EXPECT_THROW(paired_difference({}, few), InputError);
  BootstrapOptions whole;
  whole.confidence = 1.0;
  EXPECT_THROW(paired_difference({}, whole), InputError);
}

}  // namespace
}  // namespace rehab
