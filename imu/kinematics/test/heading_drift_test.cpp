// The heading drift corrector: a segment whose heading is turned away from its parent at a steady rate is
// turned back, its mean relative heading held at the reference; the root is never turned; near-vertical
// lateral axes add nothing; bad options name their field.
#include "rehab/imu/kinematics/heading_drift.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rehab/core/error.hpp"

namespace rehab::imu {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 100.0;

Eigen::Quaterniond yaw(double deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * kPi / 180.0, Eigen::Vector3d::UnitZ()));
}

// Every segment's lateral axis is its sensor's y; all sensors level. The upper arm swings about its lateral
// axis (a pitch of +-30 deg at 1 Hz: the lateral axis stays horizontal), 5 deg outward of the thorax, and
// from `drift_from_s` on its sensor's heading turns at `drift_deg_s`.
SegmentArray<Eigen::Quaterniond> sample(double t, double drift_from_s, double drift_deg_s) {
  SegmentArray<Eigen::Quaterniond> q;
  for (auto& x : q) x = Eigen::Quaterniond::Identity();
  const double swing = 30.0 * std::sin(2.0 * kPi * t) * kPi / 180.0;
  const double drift = t > drift_from_s ? drift_deg_s * (t - drift_from_s) : 0.0;
  q[index(ImuSegment::kUpperArm)] =
      yaw(5.0 + drift) * Eigen::Quaterniond(Eigen::AngleAxisd(swing, Eigen::Vector3d::UnitY()));
  return q;
}

SegmentArray<SensorAxes> level_axes() {
  SegmentArray<SensorAxes> a;
  for (auto& x : a) x.lateral = Eigen::Vector3d::UnitY();
  return a;
}

// The arm's heading in the world after the correction (deg), from its lateral axis.
double arm_heading_deg(const SegmentArray<Eigen::Quaterniond>& q) {
  const Eigen::Vector3d l = q[index(ImuSegment::kUpperArm)] * Eigen::Vector3d::UnitY();
  return std::atan2(l.y(), l.x()) * 180.0 / kPi - 90.0;
}

HeadingDriftOptions on() {
  HeadingDriftOptions o;
  o.enabled = true;
  return o;
}

TEST(HeadingDrift, ASteadyHeadingDriftIsTurnedBackToTheReference) {
  HeadingDriftCorrector drift(on(), kRate);
  const auto axes = level_axes();
  double last_heading = 0.0, uncorrected = 0.0;
  for (int k = 0; k < static_cast<int>(600 * kRate); ++k) {  // 10 minutes, 0.05 deg/s after the reference
    const double t = k / kRate;
    auto q = sample(t, 60.0, 0.05);
    drift.correct(q, axes);
    last_heading = arm_heading_deg(q);
    uncorrected = 5.0 + 0.05 * std::max(0.0, t - 60.0);
  }
  EXPECT_TRUE(drift.reference_taken());
  EXPECT_NEAR(uncorrected, 32.0, 1e-3);
  // A ramp followed by a two-stage lag (the mean over 5 s, the turn over 10 s) lags by the rate times their
  // sum: 0.05 * 15 = 0.75 deg.
  EXPECT_NEAR(last_heading, 5.0, 1.0) << "the drift of 27 deg was not turned back";
  EXPECT_NEAR(drift.correction_deg(ImuSegment::kUpperArm), -27.0, 1.0);
  EXPECT_EQ(drift.correction_deg(ImuSegment::kPelvis), 0.0) << "the root keeps its own heading";
  EXPECT_NEAR(drift.correction_deg(ImuSegment::kThorax), 0.0, 1e-9) << "no drift there";
}

TEST(HeadingDrift, WithoutDriftTheReferenceIsKeptAndNothingTurns) {
  HeadingDriftCorrector drift(on(), kRate);
  const auto axes = level_axes();
  for (int k = 0; k < static_cast<int>(120 * kRate); ++k) {
    auto q = sample(k / kRate, 1e9, 0.0);
    drift.correct(q, axes);
  }
  EXPECT_NEAR(drift.relative_heading_deg(ImuSegment::kUpperArm), 5.0, 1e-6);
  EXPECT_NEAR(drift.correction_deg(ImuSegment::kUpperArm), 0.0, 1e-6);
}

TEST(HeadingDrift, OffItChangesNothing) {
  HeadingDriftOptions o;
  o.enabled = false;
  HeadingDriftCorrector drift(o, kRate);
  const auto axes = level_axes();
  for (int k = 0; k < static_cast<int>(100 * kRate); ++k) {
    auto q = sample(k / kRate, 30.0, 0.05);
    const auto before = q;
    drift.correct(q, axes);
    for (std::size_t s = 0; s < kImuSegmentCount; ++s) ASSERT_EQ(q[s].coeffs(), before[s].coeffs());
  }
}

TEST(HeadingDrift, ANearVerticalLateralAxisAddsNothing) {
  HeadingDriftOptions o = on();
  o.min_horizontal = 0.6;
  HeadingDriftCorrector drift(o, kRate);
  auto axes = level_axes();
  // 72 deg up: with the +-30 deg swing its horizontal part is at most 0.56.
  axes[index(ImuSegment::kUpperArm)].lateral = Eigen::Vector3d(0.0, 0.3, 0.95).normalized();
  for (int k = 0; k < static_cast<int>(120 * kRate); ++k) {
    auto q = sample(k / kRate, 30.0, 0.05);
    drift.correct(q, axes);
  }
  EXPECT_EQ(drift.correction_deg(ImuSegment::kUpperArm), 0.0);
}

// Standing (no swing), the arm held 20 deg further out than while walking: that is no drift, and nothing
// turns; the drift while standing is left for the walking to show.
TEST(HeadingDrift, AStillSegmentIsNotCorrected) {
  HeadingDriftCorrector drift(on(), kRate);
  const auto axes = level_axes();
  for (int k = 0; k < static_cast<int>(120 * kRate); ++k) {
    const double t = k / kRate;
    auto q = sample(t, 1e9, 0.0);
    if (t > 70.0) {  // after the reference: standing, turned out by 20 deg
      for (auto& x : q) x = Eigen::Quaterniond::Identity();
      q[index(ImuSegment::kUpperArm)] = yaw(25.0);
    }
    drift.correct(q, axes);
  }
  // The speed's mean takes about a second to fall below the gate: the turn in it stays under 1 deg.
  EXPECT_NEAR(drift.correction_deg(ImuSegment::kUpperArm), 0.0, 1.0) << "a pause was corrected";
}

TEST(HeadingDrift, BadOptionsNameTheirField) {
  HeadingDriftOptions o;
  o.correction_s = 0.0;
  try {
    HeadingDriftCorrector d(o, kRate);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("correction_s"), std::string::npos) << e.what();
  }
  o = HeadingDriftOptions{};
  o.min_horizontal = 1.0;
  EXPECT_THROW(HeadingDriftCorrector(o, kRate), InputError);
  EXPECT_THROW(HeadingDriftCorrector(HeadingDriftOptions{}, 0.0), InputError);
}

}  // namespace
}  // namespace rehab::imu
