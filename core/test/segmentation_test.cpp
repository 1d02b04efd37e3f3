#include "rehab/core/segmentation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "synthetic.hpp"

namespace rehab {
namespace {

std::vector<CycleSpan> segment(const Trial& t, const SegmentationParams& p = {}) {
  CycleSegmenter seg(p);
  std::vector<CycleSpan> out;
  const auto& sh = t.angle(Channel::kShoulder);
  for (std::size_t i = 0; i < t.size(); ++i)
    if (auto c = seg.push(t.time_s[i], sh[i], std::isfinite(sh[i]))) out.push_back(*c);
  return out;
}

TEST(Segmentation, KnownPeriodsAreRecovered) {
  test::SyntheticGait g;
  g.periods_s = {1.0, 1.0, 1.1, 1.2, 0.9, 1.0, 1.05, 1.0};
  const auto cycles = segment(test::make_trial(g));
  ASSERT_GE(cycles.size(), 5u);
  // Each boundary sits at the same phase of its cycle, so a closed cycle's length is the period it spans,
  // up to the shift of the crossing between periods (cycle k runs from period k's to period k+1's crossing).
  for (const auto& c : cycles) {
    EXPECT_EQ(c.reject, CycleReject::kNone);
    EXPECT_GT(c.duration(), 0.85);
    EXPECT_LT(c.duration(), 1.25);
  }
  double total = 0.0;
  for (const auto& c : cycles) total += c.duration();
  EXPECT_NEAR(total / static_cast<double>(cycles.size()), 1.03, 0.08);
}

TEST(Segmentation, SteadyPeriodExact) {
  test::SyntheticGait g;
  g.periods_s.assign(10, 1.2);
  const auto cycles = segment(test::make_trial(g));
  ASSERT_GE(cycles.size(), 7u);
  for (const auto& c : cycles) EXPECT_NEAR(c.duration(), 1.2, 0.011);
}

TEST(Segmentation, WigglesDoNotSplitCycles) {
  test::SyntheticGait g;
  g.periods_s.assign(8, 1.0);
  g.noise_deg = 0.8;  // noise of 4 % of the swing: the hysteresis must absorb it
  const auto cycles = segment(test::make_trial(g));
  ASSERT_GE(cycles.size(), 5u);
  for (const auto& c : cycles) EXPECT_NEAR(c.duration(), 1.0, 0.06);
}

TEST(Segmentation, ArmHeldStillGivesNoCycles) {
  test::SyntheticGait g;
  g.periods_s.assign(8, 1.0);
  g.shoulder_amp = 1.0;  // 2 deg peak to peak < min_amplitude_deg
  EXPECT_TRUE(segment(test::make_trial(g)).empty());
}

TEST(Segmentation, GapAndLongPauseAreRejectedWithReason) {
  test::SyntheticGait g;
  g.periods_s.assign(10, 1.0);
  Trial t = test::make_trial(g);
  for (std::size_t i = 520; i < 530; ++i) t.angle(Channel::kShoulder)[i] = std::nan("");
  auto cycles = segment(t);
  int gaps = 0;
  for (const auto& c : cycles) gaps += c.reject == CycleReject::kGap;
  EXPECT_EQ(gaps, 1);

  SegmentationParams p;
  p.max_cycle_s = 0.8;
  cycles = segment(test::make_trial(g), p);
  ASSERT_FALSE(cycles.empty());
  for (const auto& c : cycles) EXPECT_EQ(c.reject, CycleReject::kTooLong);
}

}  // namespace
}  // namespace rehab
