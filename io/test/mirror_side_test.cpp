// The other pair read by every importer has the driven pair's sign conventions (issue 15: a mirrored, self
// calibration learns from the left arm and right leg and drives the left leg with what it learned). In
// symmetric walking each angle of one side is the other side's half a stride later: a channel whose sign or
// zero differed between the sides could not match at any time shift.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "rehab/io/load.hpp"
#include "signal_checks.hpp"

namespace rehab::io {
namespace {

const std::string kData = REHAB_DATA_DIR;

// The Pearson correlation of a and b shifted by `lag` samples, over the samples both have finite.
double correlation(const std::vector<double>& a, const std::vector<double>& b, std::size_t lag) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, n = 0;
  for (std::size_t i = 0; i + lag < b.size() && i < a.size(); ++i) {
    const double x = a[i], y = b[i + lag];
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    sa += x, sb += y, saa += x * x, sbb += y * y, sab += x * y, n += 1;
  }
  const double cov = sab / n - sa / n * sb / n;
  return cov / std::sqrt((saa / n - sa * sa / n / n) * (sbb / n - sb * sb / n / n));
}

struct Match {
  double correlation = -2.0;
  double lag_s = 0.0;
  double mean_difference = 0.0;  // mean of the driven side minus the other, deg
};

// The best match of `other` to `driven` over shifts of either one by up to `max_lag_s`.
Match best_match(const std::vector<double>& driven, const std::vector<double>& other, double rate_hz,
                 double max_lag_s) {
  Match best;
  const auto max_lag = static_cast<std::size_t>(max_lag_s * rate_hz);
  for (std::size_t lag = 0; lag <= max_lag; ++lag) {
    for (const bool other_later : {true, false}) {
      const double r = other_later ? correlation(driven, other, lag) : correlation(other, driven, lag);
      if (r > best.correlation)
        best = {r, (other_later ? 1.0 : -1.0) * static_cast<double>(lag) / rate_hz, 0.0};
    }
  }
  double sum = 0, n = 0;
  for (std::size_t i = 0; i < driven.size(); ++i)
    if (std::isfinite(driven[i]) && std::isfinite(other[i])) sum += driven[i] - other[i], n += 1;
  best.mean_difference = sum / n;
  return best;
}

struct Case {
  std::string path;
  double stride_s;  // about one gait cycle of this walker
};

// `min_correlation` per channel (shoulder, elbow, hip, knee): the elbow swings little and less regularly.
void expect_mirror_matches(const Case& c, const std::array<double, kChannelCount>& min_correlation) {
  LoadOptions right;  // right arm, left leg: the default rig
  LoadOptions left;
  left.side = Side::kLeftArmRightLeg;
  const Trial driven = load_trial(c.path, right);
  const Trial other = load_trial(c.path, left);
  ASSERT_EQ(driven.size(), other.size());
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    const Match m = best_match(driven.angles_deg[ch], other.angles_deg[ch], driven.rate_hz, c.stride_s);
    EXPECT_GT(m.correlation, min_correlation[ch]) << c.path << " " << kChannelNames[ch];
    // Half a stride apart, give or take a quarter: the other side's swing, not the same side's.
    EXPECT_NEAR(std::abs(m.lag_s), c.stride_s / 2, c.stride_s / 4) << c.path << " " << kChannelNames[ch];
    // The same zero: flexion from the same neutral posture on both sides. The elbow's is looser: the PiG
    // walker holds the right elbow 12 deg more bent than the left (a posture, not a convention).
    const double max_mean_difference = ch == static_cast<std::size_t>(Channel::kElbow) ? 15.0 : 10.0;
    EXPECT_LT(std::abs(m.mean_difference), max_mean_difference) << c.path << " " << kChannelNames[ch];
  }
}

TEST(MirrorSide, BvhOtherPairMatchesTheDrivenPairHalfAStrideLater) {
  for (const char* style : {"normal_001", "elderly_001", "youthful_002"})
    expect_mirror_matches({kData + "/bandai-namco-2/dataset-2_walk_" + style + ".bvh", 1.1},
                          {0.8, 0.5, 0.9, 0.9});
}

TEST(MirrorSide, AmcOtherPairMatchesTheDrivenPairHalfAStrideLater) {
  expect_mirror_matches({kData + "/cmu-gpmat/35_01.amc", 1.1}, {0.8, 0.5, 0.9, 0.9});
}

TEST(MirrorSide, C3dOtherPairMatchesTheDrivenPairHalfAStrideLater) {
  expect_mirror_matches({kData + "/btkdata-pig/PiG_Motion-FlatFoot-Full.c3d", 1.05}, {0.8, 0.5, 0.9, 0.9});
}

}  // namespace
}  // namespace rehab::io
