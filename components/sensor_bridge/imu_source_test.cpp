// The imu source's pure parts: the time alignment of per-segment samples into sets (imu_time_aligner.hpp),
// every way a set completes or is dropped, and the parameters (imu_source_params.hpp), each bad value
// refused with the parameter's name.
#include <gtest/gtest.h>

#include <string>

#include "imu_source_params.hpp"
#include "imu_time_aligner.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

constexpr std::int64_t kMs = 1'000'000;

imu::ImuSample sample(double tag) {
  imu::ImuSample x;
  x.gyr_rad_s = Eigen::Vector3d(tag, 0, 0);
  return x;
}

AlignerLimits limits() { return {4 * kMs, 100 * kMs, 1000}; }

TEST(ImuTimeAligner, ASetIsCompleteWhenEverySegmentHasASampleAtItsStamp) {
  ImuTimeAligner a(3, limits());
  std::vector<ImuTimeAligner::Set> out;
  a.push(0, 10 * kMs, sample(0), out);
  a.push(2, 10 * kMs + 3 * kMs, sample(2), out);  // within the 4 ms tolerance
  EXPECT_TRUE(out.empty());
  a.push(1, 10 * kMs - 0, sample(1), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].stamp_ns, 10 * kMs);
  for (int s = 0; s < 3; ++s) EXPECT_EQ(out[0].samples[s].gyr_rad_s.x(), s);
  EXPECT_EQ(a.counts().sets_complete, 1u);
}

TEST(ImuTimeAligner, SegmentsArrivingInAnyOrderAndInterleavedGiveEverySetInOrder) {
  ImuTimeAligner a(3, limits());
  std::vector<ImuTimeAligner::Set> out;
  // Segment 2 runs two samples ahead of segment 0, segment 1 one behind.
  for (int k = 0; k < 20; ++k) {
    a.push(2, (k + 2) * 10 * kMs, sample(k + 2), out);
    a.push(0, k * 10 * kMs, sample(k), out);
    if (k > 0) a.push(1, (k - 1) * 10 * kMs, sample(k - 1), out);
  }
  // Segment 2 began at 20 ms: the sets at 0 and 10 ms never had its sample (missing), then 20 .. 180 ms.
  ASSERT_EQ(out.size(), 17u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].stamp_ns, static_cast<std::int64_t>(i + 2) * 10 * kMs);
    for (int s = 0; s < 3; ++s) EXPECT_EQ(out[i].samples[s].gyr_rad_s.x(), static_cast<double>(i + 2));
  }
  EXPECT_EQ(a.counts().sets_dropped_missing, 2u);
  EXPECT_EQ(a.counts().missing[2], 2u);
  EXPECT_EQ(a.counts().sets_dropped_lagging, 0u);
}

TEST(ImuTimeAligner, ASegmentThatSkipsAnInstantDropsThatSetOnlyCountedAsMissing) {
  ImuTimeAligner a(3, limits());
  std::vector<ImuTimeAligner::Set> out;
  for (int k = 0; k < 5; ++k) {
    a.push(0, k * 10 * kMs, sample(k), out);
    if (k != 2) a.push(1, k * 10 * kMs, sample(k), out);  // segment 1 lost the sample at 20 ms
    a.push(2, k * 10 * kMs, sample(k), out);
  }
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[2].stamp_ns, 30 * kMs);
  EXPECT_EQ(a.counts().sets_dropped_missing, 1u);
  EXPECT_EQ(a.counts().missing[1], 1u);
  EXPECT_EQ(a.counts().missing[0] + a.counts().missing[2], 0u);
}

TEST(ImuTimeAligner, ASegmentThatLagsTooLongIsCountedAndItsSetsDroppedNotWaitedOnForever) {
  ImuTimeAligner a(3, limits());
  std::vector<ImuTimeAligner::Set> out;
  // Segment 2 is silent: sets wait up to max_lag (100 ms) of stamp time, then go, one by one.
  for (int k = 0; k <= 10; ++k) {
    a.push(0, k * 10 * kMs, sample(k), out);
    a.push(1, k * 10 * kMs, sample(k), out);
  }
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(a.counts().sets_dropped_lagging, 0u);  // 100 ms behind: not yet more than the lag
  a.push(0, 110 * kMs, sample(11), out);
  EXPECT_EQ(a.counts().sets_dropped_lagging, 1u);
  EXPECT_EQ(a.counts().lagging[2], 1u);
  // It comes back: from then on complete again.
  a.push(1, 110 * kMs, sample(11), out);
  a.push(2, 110 * kMs, sample(11), out);
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.back().stamp_ns, 110 * kMs);
  // Its late sample from 50 ms is not after its own 110 ms: refused.
  a.push(2, 50 * kMs, sample(5), out);
  EXPECT_EQ(a.counts().out_of_order[2], 1u);
}

TEST(ImuTimeAligner, TheLimitOfPendingSamplesBoundsTheMemoryWhateverTheStamps) {
  ImuTimeAligner a(2, {4 * kMs, 1000 * 1000 * kMs, 5});
  std::vector<ImuTimeAligner::Set> out;
  for (int k = 0; k < 100; ++k) a.push(0, k * kMs * 10, sample(k), out);  // segment 1 never sends
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(a.counts().sets_dropped_lagging, 95u);
  EXPECT_EQ(a.counts().samples[0], 100u);
}

TEST(ImuTimeAligner, DuplicateAndBackwardStampsAreRefusedPerSegment) {
  ImuTimeAligner a(1, limits());
  std::vector<ImuTimeAligner::Set> out;
  a.push(0, 10 * kMs, sample(0), out);
  a.push(0, 10 * kMs, sample(1), out);
  a.push(0, 5 * kMs, sample(2), out);
  a.push(7, 5 * kMs, sample(2), out);  // not a segment of this set: ignored
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(a.counts().out_of_order[0], 2u);
}

TEST(ImuTimeAligner, BadConstructionIsAnInputError) {
  EXPECT_THROW(ImuTimeAligner(0, limits()), InputError);
  EXPECT_THROW(ImuTimeAligner(7, limits()), InputError);
  EXPECT_THROW(ImuTimeAligner(3, {-1, 100, 10}), InputError);
}

Params params(const std::string& yaml_body) {
  return Params::from_yaml_text("sensor_bridge:\n  ros__parameters:\n" + yaml_body, "test.yaml",
                                "sensor_bridge");
}

std::string error_of(const std::string& yaml_body, bool leg = false) {
  Params p = params(yaml_body);
  try {
    (void)read_imu_source_params(p, Side::kRightArmLeftLeg, leg);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ImuSourceParams, DefaultsAreTheRigsTopicNamingAndTheArmOnly) {
  Params p = params("    imu:\n      calibration: cal.yaml\n");
  const ImuSourceParams r = read_imu_source_params(p, Side::kRightArmLeftLeg, false);
  EXPECT_EQ(r.calibration, "cal.yaml");
  EXPECT_EQ(r.segments, 3u);
  EXPECT_EQ(r.topics[0], "/rehab/imu/thorax/data_raw");
  EXPECT_EQ(r.topics[2], "/rehab/imu/right_forearm/data_raw");
  EXPECT_EQ(r.aligner.tolerance_ns, 4 * kMs);
  EXPECT_EQ(r.aligner.max_lag_ns, 100 * kMs);
  Params q = params("    imu:\n      calibration: c\n      topics:\n        thorax: /imu/thorax\n");
  const ImuSourceParams l = read_imu_source_params(q, Side::kLeftArmRightLeg, true);
  EXPECT_EQ(l.segments, 6u);
  EXPECT_EQ(l.topics[0], "/imu/thorax");
  EXPECT_EQ(l.topics[5], "/rehab/imu/right_shank/data_raw");
}

TEST(ImuSourceParams, EachBadValueIsRefusedNamingItsParameter) {
  EXPECT_NE(error_of("    imu:\n      calibration: \"\"\n").find("'imu.calibration': required"),
            std::string::npos);
  EXPECT_NE(error_of("    imu:\n      calibration: c\n      topics:\n        forearm: imu/forearm\n")
                .find("'imu.topics.forearm': 'imu/forearm' is not a ROS topic name: must be absolute"),
            std::string::npos);
  EXPECT_NE(error_of("    imu:\n      calibration: c\n      topics:\n        thorax: /imu//t\n")
                .find("'imu.topics.thorax'"),
            std::string::npos);
  EXPECT_NE(error_of("    imu:\n      calibration: c\n      topics:\n        thorax: /imu/t-1\n")
                .find("character '-'"),
            std::string::npos);
  EXPECT_NE(
      error_of("    imu:\n      calibration: c\n      topics:\n        thorax: /imu/1t\n").find("digit"),
      std::string::npos);
  EXPECT_NE(
      error_of(
          "    imu:\n      calibration: c\n      topics:\n        upper_arm: /rehab/imu/thorax/data_raw\n")
          .find("'imu.topics.thorax' and 'imu.topics.upper_arm'"),
      std::string::npos);
  EXPECT_NE(error_of("    imu:\n      calibration: c\n      sync_tolerance_s: 0.2\n")
                .find("'imu.sync_tolerance_s'"),
            std::string::npos);
  EXPECT_NE(error_of("    imu:\n      calibration: c\n      max_lag_s: 0\n").find("imu.max_lag_s"),
            std::string::npos);
  EXPECT_NE(error_of("    imu:\n      calibration: c\n      max_calibration_age_h: x\n")
                .find("imu.max_calibration_age_h"),
            std::string::npos);
  // A leg topic the same as an arm one matters only with the leg.
  const std::string dup =
      "    imu:\n      calibration: c\n      topics:\n        shank: /rehab/imu/thorax/data_raw\n";
  EXPECT_EQ(error_of(dup, false), "");
  EXPECT_NE(error_of(dup, true).find("'imu.topics.shank'"), std::string::npos);
}

TEST(RosTopicName, Rules) {
  EXPECT_EQ(ros_topic_name_problem("/imu/data_raw"), "");
  EXPECT_EQ(ros_topic_name_problem("/a_1/B2"), "");
  EXPECT_NE(ros_topic_name_problem(""), "");
  EXPECT_NE(ros_topic_name_problem("/"), "");
  EXPECT_NE(ros_topic_name_problem("/a/"), "");
  EXPECT_NE(ros_topic_name_problem("/a b"), "");
}

}  // namespace
}  // namespace rehab::components
