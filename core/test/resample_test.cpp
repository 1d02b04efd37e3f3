#include "rehab/core/resample.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kAmplitudeDeg = 30.0;
constexpr double kFrequencyHz = 1.1;  // a gait-like cycle; its peaks fall between the 30 Hz samples

double sine(double t) { return kAmplitudeDeg * std::sin(2.0 * kPi * kFrequencyHz * t); }

Trial sine_trial(std::size_t n, double rate_hz) {
  Trial t;
  t.name = "sine.bvh";
  t.rate_hz = rate_hz;
  t.foot_strikes_s = {0.5, 1.4};
  t.foot_offs_s = {0.9};
  for (std::size_t i = 0; i < n; ++i) {
    const double time = static_cast<double>(i) / rate_hz;
    t.time_s.push_back(time);
    for (auto& channel : t.angles_deg) channel.push_back(sine(time));
  }
  return t;
}

// Linear interpolation of the same samples, the baseline cubic interpolation must beat.
double linear_at(const Trial& t, double time) {
  const double u = time * t.rate_hz;
  const std::size_t i = std::min(static_cast<std::size_t>(u), t.size() - 2);
  const double s = u - static_cast<double>(i);
  const std::vector<double>& x = t.angle(Channel::kShoulder);
  return x[i] + s * (x[i + 1] - x[i]);
}

TEST(Resample, GridSizeAndSpacing) {
  const Trial in = sine_trial(91, 30.0);  // 0 .. 3.0 s
  const Trial out = resample(in, 100.0);
  ASSERT_EQ(out.size(), 301u);
  EXPECT_EQ(out.rate_hz, 100.0);
  EXPECT_EQ(out.time_s.front(), 0.0);
  EXPECT_NEAR(out.time_s.back(), 3.0, 1e-12);
  for (std::size_t j = 1; j < out.size(); ++j) EXPECT_NEAR(out.time_s[j] - out.time_s[j - 1], 0.01, 1e-12);
  for (const auto& channel : out.angles_deg) EXPECT_EQ(channel.size(), out.size());
  EXPECT_NO_THROW(validate(out));
}

TEST(Resample, NeverExtrapolatesPastLastSample) {
  const Trial in = sine_trial(92, 30.0);  // last sample at 3.0333 s
  const Trial out = resample(in, 100.0);
  ASSERT_EQ(out.size(), 304u);  // 0 .. 3.03 s
  EXPECT_LE(out.time_s.back(), in.time_s.back());
  EXPECT_GT(out.time_s.back() + 0.01, in.time_s.back());
}

TEST(Resample, MatchesAnalyticSine) {
  const Trial out = resample(sine_trial(91, 30.0), 100.0);
  double interior_error = 0.0;
  double end_error = 0.0;
  for (std::size_t j = 0; j < out.size(); ++j) {
    const double error = std::abs(out.angle(Channel::kKnee)[j] - sine(out.time_s[j]));
    const double u = out.time_s[j] * 30.0;  // position in input samples
    double& worst = (u >= 1.0 && u <= 89.0) ? interior_error : end_error;
    worst = std::max(worst, error);
  }
  // Measured 0.006 deg inside (full 4-point stencils) on this 30 deg, 1.1 Hz sine; an indexing or
  // coefficient mistake costs degrees. The first and last segments use a one-sided tangent and are
  // only second-order: 0.51 deg here, where the sine starts at its steepest.
  EXPECT_LT(interior_error, 0.02);
  EXPECT_LT(end_error, 0.6);
}

TEST(Resample, PreservesPeaksBetterThanLinear) {
  const Trial in = sine_trial(91, 30.0);
  const Trial out = resample(in, 100.0);
  double cubic_peak = -1e9;
  double linear_peak = -1e9;
  for (std::size_t j = 0; j < out.size(); ++j) {
    cubic_peak = std::max(cubic_peak, out.angle(Channel::kShoulder)[j]);
    linear_peak = std::max(linear_peak, linear_at(in, out.time_s[j]));
  }
  // The true peak is kAmplitudeDeg; linear interpolation cuts the corner between samples.
  EXPECT_LT(std::abs(cubic_peak - kAmplitudeDeg), 0.5 * std::abs(linear_peak - kAmplitudeDeg));
  EXPECT_LT(std::abs(cubic_peak - kAmplitudeDeg), 0.1);
}

TEST(Resample, NaNGapStaysInsideItsStencil) {
  Trial in = sine_trial(91, 30.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 40; i <= 42; ++i) in.angle(Channel::kElbow)[i] = nan;
  const Trial out = resample(in, 100.0);
  std::size_t nan_count = 0;
  for (std::size_t j = 0; j < out.size(); ++j) {
    const double u = out.time_s[j] * in.rate_hz;  // position in input samples
    const double value = out.angle(Channel::kElbow)[j];
    const bool on_sample = std::abs(u - std::round(u)) < 1e-9;
    // Segments 38..43 use one of samples 40..42 in their 4-point stencil; new samples lying exactly on a
    // measured input sample (39, 43) keep it.
    const bool touches_gap = u > 38.0 + 1e-9 && u < 44.0 - 1e-9 && !(on_sample && (u < 39.5 || u > 42.5));
    if (touches_gap) {
      EXPECT_TRUE(std::isnan(value)) << "u = " << u;
    } else {
      EXPECT_TRUE(std::isfinite(value)) << "u = " << u;
    }
    if (std::isnan(value)) ++nan_count;
  }
  EXPECT_GT(nan_count, 0u);
  // The other channels never see the gap.
  for (double v : out.angle(Channel::kShoulder)) EXPECT_TRUE(std::isfinite(v));
}

TEST(Resample, NaNAtTheEndUsesOneSidedStencil) {
  Trial in = sine_trial(31, 30.0);
  in.angle(Channel::kHip).back() = std::numeric_limits<double>::quiet_NaN();
  const Trial out = resample(in, 100.0);
  EXPECT_TRUE(std::isnan(out.angle(Channel::kHip).back()));
  // Segment 28..29 has the last sample (30) in its stencil, segment 27..28 does not.
  const std::size_t j_in_27_28 = 92;  // u = 27.6
  EXPECT_TRUE(std::isfinite(out.angle(Channel::kHip)[j_in_27_28]));
  EXPECT_TRUE(std::isnan(out.angle(Channel::kHip)[96]));  // u = 28.8
}

TEST(Resample, SameRateReturnsCopy) {
  Trial in = sine_trial(50, 100.0);
  in.angle(Channel::kKnee)[10] = std::numeric_limits<double>::quiet_NaN();
  const Trial out = resample(in, 100.0);
  EXPECT_EQ(out.time_s, in.time_s);
  EXPECT_EQ(out.angle(Channel::kShoulder), in.angle(Channel::kShoulder));
  EXPECT_TRUE(std::isnan(out.angle(Channel::kKnee)[10]));
}

TEST(Resample, KeepsMetadataAndEvents) {
  Trial in = sine_trial(121, 120.0);
  in.side = Side::kLeftArmRightLeg;
  in.start_time_s = 2.5;
  in.source_format = "amc";
  const Trial out = resample(in, 100.0);
  EXPECT_EQ(out.size(), 101u);
  EXPECT_EQ(out.name, in.name);
  EXPECT_EQ(out.side, in.side);
  EXPECT_EQ(out.source_format, "amc");
  EXPECT_EQ(out.start_time_s, 2.5);
  EXPECT_EQ(out.foot_strikes_s, in.foot_strikes_s);
  EXPECT_EQ(out.foot_offs_s, in.foot_offs_s);
  // 120 -> 100 Hz: every fifth new sample lands on an old one exactly.
  EXPECT_EQ(out.angle(Channel::kElbow)[5], in.angle(Channel::kElbow)[6]);
}

TEST(Resample, TwoSamplesInterpolateBetweenThem) {
  Trial in = sine_trial(2, 10.0);
  in.angle(Channel::kShoulder) = {0.0, 10.0};
  const Trial out = resample(in, 100.0);
  ASSERT_EQ(out.size(), 11u);
  EXPECT_DOUBLE_EQ(out.angle(Channel::kShoulder)[0], 0.0);
  EXPECT_DOUBLE_EQ(out.angle(Channel::kShoulder)[5], 5.0);
  EXPECT_DOUBLE_EQ(out.angle(Channel::kShoulder)[10], 10.0);
}

TEST(Resample, RejectsBadRateNamingTrial) {
  const Trial in = sine_trial(10, 30.0);
  for (double rate : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    try {
      resample(in, rate);
      ADD_FAILURE() << "no error for rate " << rate;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("sine.bvh"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("rate_hz"), std::string::npos) << e.what();
    }
  }
}

// Found by fuzzing (tests/fuzz/regressions/c3d/): a C3D frame rate of about 1e-38 Hz asked for 1e40 samples.
TEST(Resample, RefusesAGridOfMoreThanAHundredMillionSamplesNamingTrial) {
  const Trial in = sine_trial(10, 1e-6);  // 9 samples a million seconds apart
  try {
    resample(in, 100.0);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sine.bvh"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("10^8 samples"), std::string::npos) << e.what();
  }
}

TEST(Resample, RejectsInvalidTrial) {
  Trial in = sine_trial(10, 30.0);
  in.angle(Channel::kHip).pop_back();
  EXPECT_THROW(resample(in, 100.0), InputError);
}

}  // namespace
}  // namespace rehab
