#include "rehab/core/rate_filter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

std::vector<double> sine(std::size_t n, double rate_hz, double amp, double period_s) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = amp * std::sin(6.283185307179586 * static_cast<double>(i) / rate_hz / period_s);
  return v;
}

TEST(RateFilter, BoundsCoverTheSineRateWithMargin) {
  const auto v = sine(2000, 100.0, 20.0, 1.0);
  RateFilterParams p;
  p.min_half_width_deg_s = 0.0;  // the percentile statistic alone
  const RateBounds b = learn_rate_bounds(backward_rates(v, 100.0), p);
  const double peak_rate = 20.0 * 6.283185307179586;  // amp * omega
  EXPECT_LT(b.lower_deg_s, -peak_rate);
  EXPECT_GT(b.upper_deg_s, peak_rate);
  EXPECT_LT(b.upper_deg_s, 1.6 * peak_rate);  // margin 25 % of the band, not more
}

// The bounds are the interpolated percentiles of the finite rates, exactly (written out here by sorting).
TEST(RateFilter, BoundsAreTheInterpolatedPercentilesOfTheFiniteRates) {
  std::mt19937 rng(3);
  std::normal_distribution<double> rate(5.0, 80.0);
  for (std::size_t n : {21, 22, 137, 5000}) {  // one of each is a NaN
    std::vector<double> rates(n);
    for (double& r : rates) r = rate(rng);
    rates[n / 2] = std::numeric_limits<double>::quiet_NaN();  // ignored
    rates.push_back(std::numeric_limits<double>::quiet_NaN());
    std::vector<double> sorted;
    for (double r : rates)
      if (std::isfinite(r)) sorted.push_back(r);
    std::sort(sorted.begin(), sorted.end());
    const auto at = [&](double p) {
      const double pos = p / 100.0 * static_cast<double>(sorted.size() - 1);
      const auto lo = static_cast<std::size_t>(std::floor(pos));
      const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
      return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
    };
    RateFilterParams p;
    p.margin_fraction = 0.0;
    p.min_half_width_deg_s = 0.0;
    for (double lower : {0.0, 0.5, 2.5, 50.0}) {
      p.lower_percentile = lower;
      p.upper_percentile = 100.0 - lower;
      const RateBounds b = learn_rate_bounds(rates, p);
      EXPECT_EQ(b.lower_deg_s, std::min(at(lower), 0.0)) << n << " " << lower;
      EXPECT_EQ(b.upper_deg_s, std::max(at(100.0 - lower), 0.0)) << n << " " << lower;
    }
  }
}

TEST(RateFilter, BandIsNeverNarrowerThanPlausibleHumanRates) {
  // Learned on slow walking (peak 63 deg/s), the band still passes a faster patient's 400 deg/s swing.
  const RateBounds b =
      learn_rate_bounds(backward_rates(sine(2000, 100.0, 10.0, 1.0), 100.0), RateFilterParams{});
  EXPECT_LE(b.lower_deg_s, -500.0);
  EXPECT_GE(b.upper_deg_s, 500.0);
  EXPECT_TRUE(b.contains(400.0));
  EXPECT_FALSE(b.contains(3000.0));  // a marker swap: 30 deg in 10 ms
}

TEST(RateFilter, SpikeIsRejectedAndOnlyTheSpike) {
  auto v = sine(1000, 100.0, 20.0, 1.0);
  const RateBounds b = learn_rate_bounds(backward_rates(v, 100.0), RateFilterParams{});
  v[500] += 30.0;  // a marker swap: one sample 30 deg off
  RateGate gate(b, 0.1);
  int rejected = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const bool ok = gate.accept(static_cast<double>(i) / 100.0, v[i]);
    if (!ok) {
      ++rejected;
      EXPECT_EQ(i, 500u);
    }
  }
  EXPECT_EQ(rejected, 1);
}

TEST(RateFilter, StepReanchorsAfterMaxHold) {
  auto v = sine(1000, 100.0, 20.0, 1.0);
  const RateBounds b = learn_rate_bounds(backward_rates(v, 100.0), RateFilterParams{});
  for (std::size_t i = 500; i < v.size(); ++i) v[i] += 40.0;  // a real offset change (re-placed sensor)
  RateGate gate(b, 0.1);
  int rejected = 0;
  for (std::size_t i = 0; i < v.size(); ++i)
    rejected += gate.accept(static_cast<double>(i) / 100.0, v[i]) ? 0 : 1;
  EXPECT_GT(rejected, 5);
  EXPECT_LE(rejected, 12);  // ~0.1 s of hold, then the gate follows the signal again
}

TEST(RateFilter, NanIsNeverAccepted) {
  RateGate gate(RateBounds{-100, 100}, 0.1);
  EXPECT_TRUE(gate.accept(0.0, 1.0));
  EXPECT_FALSE(gate.accept(0.01, std::nan("")));
  EXPECT_TRUE(gate.accept(0.02, 1.5));
}

TEST(RateFilter, TooFewRatesIsAnError) {
  EXPECT_THROW(learn_rate_bounds({1.0, 2.0, std::nan("")}, RateFilterParams{}), InputError);
}

}  // namespace
}  // namespace rehab
