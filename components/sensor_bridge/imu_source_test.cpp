// The imu source's pure parts: the time alignment of per-segment samples into sets (imu_time_aligner.hpp),
// every way a set completes or is dropped, and the parameters (imu_source_params.hpp), each bad value
// refused with the parameter's name.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "imu_source_params.hpp"
#include "imu_time_aligner.hpp"
#include "mvn_angles.hpp"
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
  EXPECT_FALSE(r.reliable);  // best effort: a ROS 2 driver's SensorDataQoS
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

// ---- MVN samples -> the rig's angles (mvn_angles.hpp) ----

// A rotation about MVN's y (left) axis: positive turns z (up) towards x (forward)... and -z (down) back.
Eigen::Quaterniond about_left(double deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitY()));
}

mvn::MvnSample pose_sample(const std::map<std::uint32_t, Eigen::Quaterniond>& q) {
  mvn::MvnSample s;
  for (const auto& [id, o] : q) {
    mvn::SegmentPose p;
    p.segment_id = id;
    p.orientation = o;
    s.poses.push_back(p);
  }
  return s;
}

TEST(MvnAngles, TheNPoseIsZeroEverywhere) {
  // Right arm (T8 5, upper arm 9, forearm 10), left leg (pelvis 1, thigh 20, shank 21): MVN's N-pose has
  // every segment frame aligned with the world.
  const auto a = mvn_segment_angles(pose_sample({{5, {1, 0, 0, 0}},
                                                 {9, {1, 0, 0, 0}},
                                                 {10, {1, 0, 0, 0}},
                                                 {1, {1, 0, 0, 0}},
                                                 {20, {1, 0, 0, 0}},
                                                 {21, {1, 0, 0, 0}}}),
                                    Side::kRightArmLeftLeg);
  ASSERT_TRUE(a.has_value());
  for (double v : *a) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(MvnAngles, ForearmAndThighForwardAreElbowHipAndKneeAtNinetyDegrees) {
  // A -90 deg turn about y takes -z (a segment hanging down) to +x (forward): the forearm points forward
  // (elbow 90, the upper arm still down: shoulder 0), the thigh points forward (hip 90) with the shank still
  // hanging (knee 90).
  const auto a = mvn_segment_angles(pose_sample({{5, {1, 0, 0, 0}},
                                                 {9, {1, 0, 0, 0}},
                                                 {10, about_left(-90)},
                                                 {1, {1, 0, 0, 0}},
                                                 {20, about_left(-90)},
                                                 {21, {1, 0, 0, 0}}}),
                                    Side::kRightArmLeftLeg);
  ASSERT_TRUE(a.has_value());
  EXPECT_NEAR((*a)[0], 0.0, 1e-9);
  EXPECT_NEAR((*a)[1], 90.0, 1e-9);
  EXPECT_NEAR((*a)[2], 90.0, 1e-9);
  EXPECT_NEAR((*a)[3], 90.0, 1e-9);
  // The upper arm forward: shoulder flexion 90. The whole body turned about z changes nothing.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()));
  const auto b = mvn_segment_angles(pose_sample({{5, turn},
                                                 {9, turn * about_left(-90)},
                                                 {10, turn * about_left(-90)},
                                                 {1, turn},
                                                 {20, turn},
                                                 {21, turn}}),
                                    Side::kRightArmLeftLeg);
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR((*b)[0], 90.0, 1e-9);
  EXPECT_NEAR((*b)[1], 0.0, 1e-6);
}

TEST(MvnAngles, ASampleWithoutOneOfTheSixSegmentsGivesNothing) {
  // The left arm's segments (13, 14) are not the driving arm of right-arm-left-leg.
  EXPECT_FALSE(mvn_segment_angles(pose_sample({{5, {1, 0, 0, 0}},
                                               {13, {1, 0, 0, 0}},
                                               {14, {1, 0, 0, 0}},
                                               {1, {1, 0, 0, 0}},
                                               {20, {1, 0, 0, 0}},
                                               {21, {1, 0, 0, 0}}}),
                                  Side::kRightArmLeftLeg)
                   .has_value());
}

TEST(MvnAngles, JointAnglesAreTheZRotationOfShoulderElbowHipKnee) {
  mvn::MvnSample s;
  s.type = mvn::MessageType::kJointAngles;
  auto joint = [&](std::uint32_t parent, std::uint32_t child, double z) {
    mvn::JointAngle j;
    j.parent_connection = 256 * parent + 3;  // the point id (low byte) does not matter
    j.child_connection = 256 * child;
    j.rotation_deg = {1.0, 2.0, z};
    s.joints.push_back(j);
  };
  // Left arm, right leg: jLeftShoulder 12 -> 13, jLeftElbow 13 -> 14, jRightHip 1 -> 16, jRightKnee 16 -> 17.
  joint(12, 13, 25.0);
  joint(13, 14, 60.0);
  joint(1, 16, 15.0);
  joint(16, 17, 40.0);
  joint(9, 10, 99.0);  // the right elbow: not the driving arm here
  const auto a = mvn_joint_angles(s, Side::kLeftArmRightLeg);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(*a, (std::array<double, 4>{25.0, 60.0, 15.0, 40.0}));
  EXPECT_FALSE(mvn_joint_angles(s, Side::kRightArmLeftLeg).has_value());  // no jRightShoulder, jLeftHip
}

TEST(MvnSourceParams, DefaultsAndBadValues) {
  Params p = params("    mvn:\n      port: 0\n");
  const MvnSourceParams m = read_mvn_source_params(p);
  EXPECT_EQ(m.port, 0);
  EXPECT_FALSE(m.joint_angles);
  EXPECT_EQ(m.bind_address, "127.0.0.1");
  Params bad = params("    mvn:\n      angles: euler\n");
  try {
    (void)read_mvn_source_params(bad);
    ADD_FAILURE() << "mvn.angles euler accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'mvn.angles': 'euler' is not segments"), std::string::npos)
        << e.what();
  }
  Params port = params("    mvn:\n      port: 70000\n");
  EXPECT_THROW((void)read_mvn_source_params(port), InputError);
  Params unused = params("    mvn:\n      angles: euler\n");
  EXPECT_NO_THROW((void)read_mvn_source_params(unused, false));  // another source.kind: declared only
}

}  // namespace
}  // namespace rehab::components
