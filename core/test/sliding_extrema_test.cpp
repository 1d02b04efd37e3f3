#include "rehab/core/sliding_extrema.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <random>

namespace rehab {
namespace {

// The plain definition it replaces: every sample of the window kept, scanned on every push.
struct ScanWindow {
  std::deque<std::pair<double, double>> samples;
  void push(double t, double v) { samples.emplace_back(t, v); }
  void expire_before(double t_min) {
    while (!samples.empty() && samples.front().first < t_min) samples.pop_front();
  }
  double min() const {
    double m = samples.front().second;
    for (const auto& s : samples) m = std::min(m, s.second);
    return m;
  }
  double max() const {
    double m = samples.front().second;
    for (const auto& s : samples) m = std::max(m, s.second);
    return m;
  }
};

TEST(SlidingExtrema, EqualsAFullScanOnRandomStreams) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> value(-50.0, 50.0);
  std::uniform_real_distribution<double> step(0.0, 0.02);  // irregular sampling, repeated stamps included
  std::uniform_int_distribution<int> coarse(0, 3);         // ties: values on a coarse grid part of the time
  for (double window_s : {0.05, 0.5, 3.0}) {
    SlidingExtrema fast;
    ScanWindow plain;
    double t = 0.0;
    for (int i = 0; i < 20000; ++i) {
      t += coarse(rng) == 0 ? 0.0 : step(rng);
      const double v = coarse(rng) == 0 ? static_cast<double>(coarse(rng)) : value(rng);
      fast.push(t, v);
      plain.push(t, v);
      fast.expire_before(t - window_s);
      plain.expire_before(t - window_s);
      ASSERT_FALSE(fast.empty());
      ASSERT_EQ(fast.min(), plain.min()) << "window " << window_s << " sample " << i;
      ASSERT_EQ(fast.max(), plain.max()) << "window " << window_s << " sample " << i;
    }
  }
}

TEST(SlidingExtrema, ExpiresEverythingOlderAndClears) {
  SlidingExtrema w;
  w.push(0.0, 5.0);
  w.push(1.0, -5.0);
  w.push(2.0, 1.0);
  EXPECT_EQ(w.min(), -5.0);
  EXPECT_EQ(w.max(), 5.0);
  w.expire_before(0.5);  // the 5 goes
  EXPECT_EQ(w.max(), 1.0);
  EXPECT_EQ(w.min(), -5.0);
  w.expire_before(1.5);  // the -5 goes
  EXPECT_EQ(w.min(), 1.0);
  w.expire_before(3.0);
  EXPECT_TRUE(w.empty());
  w.push(4.0, 2.0);
  w.clear();
  EXPECT_TRUE(w.empty());
}

TEST(SlidingExtrema, MonotonicStreamsKeepTheRingGrowingCorrectly) {
  // A rising stream keeps every sample on the min wedge: the ring must grow past its first capacity and
  // wrap around while it does.
  SlidingExtrema w;
  for (int i = 0; i < 1000; ++i) {
    w.push(i, i);
    if (i % 3 == 0) w.expire_before(i - 200);
    ASSERT_EQ(w.max(), i);
    ASSERT_EQ(w.min(), std::max(0, i - (i % 3 == 0 ? 200 : 200 + i % 3)));
  }
}

}  // namespace
}  // namespace rehab
