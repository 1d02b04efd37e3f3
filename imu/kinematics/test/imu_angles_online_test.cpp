// The online angles (imu_angles_online.hpp): sample by sample they give exactly what the batch steps give
// (find_static_pose_end, the N-pose's biases, sensor_orientations, heading_alignment) with the per-sample
// angle definition; the N-pose is found in one pass, a short one is refused and searched again, the
// driver's orientation is used where it is given, and a bad sample gives NaN, never a throw.
#include "rehab/imu/kinematics/imu_angles_online.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/imu/kinematics/from_bvh.hpp"
#include "rehab/imu/kinematics/imu_angles.hpp"
#include "rehab/imu/kinematics/sensor_calibration.hpp"
#include "rehab/imu/kinematics/synth.hpp"
#include "rehab/io/bvh_motion.hpp"

namespace rehab::imu {
namespace {

const std::string kWalk = std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_002.bvh";

const SyntheticRecording& recording() {
  static const SyntheticRecording rec = synthesize(skeleton_motion(io::read_bvh_motion(kWalk, {})), {});
  return rec;
}

const SensorCalibration& calibration() {
  static const SensorCalibration cal = calibrate_sensors(recording().stream, {});
  return cal;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::vector<OnlineImuAngles::Angles> run_online(const ImuStream& stream, OnlineImuAngles& online) {
  std::vector<OnlineImuAngles::Angles> out;
  for (const auto& x : stream.samples) online.push(x, out);
  online.finish(out);
  return out;
}

TEST(OnlineImuAngles, SampleBySampleEqualsTheBatchStepsBitForBit) {
  const ImuStream& stream = recording().stream;
  // The batch steps, as rehab imu angles ran them before it was online.
  const std::size_t static_end = find_static_pose_end(stream, {});
  SegmentArray<SensorAxes> axes = calibration().sensor;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < static_end; ++k) b += stream.samples[k][s].gyr_rad_s;
    axes[s].gyro_bias_rad_s = b / static_cast<double>(static_end);
  }
  const auto q = sensor_orientations(stream, axes, fusion_factory());
  const auto heading = heading_alignment(q[static_end - 1], axes);

  OnlineImuAngles online(calibration().sensor, stream.rate_hz);
  const auto out = run_online(stream, online);
  ASSERT_EQ(online.phase(), OnlineImuAngles::Phase::kTracking);
  EXPECT_EQ(online.static_end(), static_end);
  EXPECT_EQ(online.alignment_sample(), static_end - 1);
  ASSERT_EQ(out.size(), stream.samples.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    ASSERT_EQ(out[k].sample, k);
    SegmentArray<Eigen::Quaterniond> aligned;
    for (std::size_t s = 0; s < kImuSegmentCount; ++s) aligned[s] = heading[s] * q[k][s];
    const auto want = imu_joint_angles_at(aligned, axes);
    for (int c = 0; c < 4; ++c)
      ASSERT_TRUE(same_bits(out[k].deg[c], want[c]))
          << "sample " << k << " channel " << c << ": " << out[k].deg[c] << " vs " << want[c];
  }
}

TEST(OnlineImuAngles, AnglesAreHeldUntilTheNPoseEndsThenComeOutTogether) {
  const ImuStream& stream = recording().stream;
  OnlineImuAngles online(calibration().sensor, stream.rate_hz);
  std::vector<OnlineImuAngles::Angles> out;
  std::size_t k = 0;
  for (; k < stream.samples.size() && online.phase() == OnlineImuAngles::Phase::kNPose; ++k) {
    EXPECT_TRUE(out.empty()) << "sample " << k;
    online.push(stream.samples[k], out);
  }
  // Released by the first sample that moves: every held sample, this one included, in order.
  ASSERT_EQ(online.phase(), OnlineImuAngles::Phase::kTracking);
  ASSERT_EQ(out.size(), k);
  EXPECT_GT(k, online.static_end());
  EXPECT_EQ(out.back().sample, k - 1);
  online.push(stream.samples[k], out);
  ASSERT_EQ(out.size(), k + 1);  // then one in, one out
  EXPECT_EQ(out.back().sample, k);
}

TEST(OnlineImuAngles, PerSampleAnglesAgreeWithTheBatchFunctionWithinAFewTenthsOfADegree) {
  // The batch function (imu_joint_angles, the accuracy tables) takes the thorax's and the knee's lateral
  // axes as the trial's means; the online one the calibration's. Measured here, on the walk.
  const ImuStream& stream = recording().stream;
  OnlineImuAngles online(calibration().sensor, stream.rate_hz);
  const auto out = run_online(stream, online);
  const auto q = sensor_orientations(stream, online.axes(), fusion_factory());
  const auto batch = imu_joint_angles(q, online.axes(), online.alignment_sample());
  std::array<double, 4> worst{};
  for (std::size_t k = recording().walk_start; k < out.size(); ++k)
    for (int c = 0; c < 4; ++c) worst[c] = std::max(worst[c], std::abs(out[k].deg[c] - batch[k][c]));
  std::printf("online vs batch, walk, max |difference|: shoulder %.3f elbow %.3f hip %.3f knee %.3f deg\n",
              worst[0], worst[1], worst[2], worst[3]);
  EXPECT_EQ(worst[1], 0.0);  // the elbow is an included angle: no lateral axis
  EXPECT_LT(worst[0], 2.0);
  EXPECT_LT(worst[2], 2.0);
  EXPECT_LT(worst[3], 2.0);
}

TEST(OnlineImuAngles, ATooShortNPoseIsRefusedAndTheSearchStartsAgain) {
  const ImuStream& full = recording().stream;
  // 0.5 s of stillness, one jolt, then the whole recording: the first pose is refused, the second found.
  ImuStream stream;
  stream.rate_hz = full.rate_hz;
  for (std::size_t k = 0; k < 50; ++k) stream.samples.push_back(full.samples[k]);
  auto jolt = full.samples[0];
  for (auto& x : jolt) x.gyr_rad_s += Eigen::Vector3d(0, 0, 1.0);
  stream.samples.push_back(jolt);
  for (const auto& x : full.samples) stream.samples.push_back(x);
  OnlineImuAngles online(calibration().sensor, stream.rate_hz);
  const auto out = run_online(stream, online);
  EXPECT_EQ(online.npose_refusals(), 1u);
  EXPECT_NE(online.last_refusal().find("holds still for 0.5 s"), std::string::npos) << online.last_refusal();
  ASSERT_EQ(online.phase(), OnlineImuAngles::Phase::kTracking);
  // The angles start after the jolt, at the recording's own first sample.
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.front().sample, 51u);
  EXPECT_EQ(out.size(), full.samples.size());
  EXPECT_EQ(online.static_end(), 51 + find_static_pose_end(full, {}));
}

TEST(OnlineImuAngles, ARecordingThatNeverMovesEndsItsNPoseAtFinish) {
  const ImuStream& full = recording().stream;
  OnlineImuAngles online(calibration().sensor, full.rate_hz);
  std::vector<OnlineImuAngles::Angles> out;
  for (std::size_t k = 0; k < 150; ++k) online.push(full.samples[k], out);
  EXPECT_TRUE(out.empty());
  online.finish(out);
  EXPECT_EQ(out.size(), 150u);
  EXPECT_EQ(online.phase(), OnlineImuAngles::Phase::kTracking);
  // Too short (0.5 s < min_static_s 1 s): refused at finish, nothing out.
  OnlineImuAngles short_one(calibration().sensor, full.rate_hz);
  std::vector<OnlineImuAngles::Angles> none;
  for (std::size_t k = 0; k < 50; ++k) short_one.push(full.samples[k], none);
  short_one.finish(none);
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(short_one.npose_refusals(), 1u);
}

TEST(OnlineImuAngles, ANPoseHeldLongerThanTheLimitIsTakenAsEndedThereSoNothingGrowsWithoutBound) {
  const ImuStream& full = recording().stream;
  OnlineAnglesOptions o;
  o.max_npose_s = 2.0;  // the recording's N-pose lasts about 3 s
  OnlineImuAngles online(calibration().sensor, full.rate_hz, fusion_factory(), o);
  std::vector<OnlineImuAngles::Angles> out;
  for (std::size_t k = 0; k < 200; ++k) online.push(full.samples[k], out);
  ASSERT_EQ(online.phase(), OnlineImuAngles::Phase::kTracking);
  EXPECT_EQ(out.size(), 200u);
  // The bias from the pose's first 2 s, less the last 0.1 s.
  EXPECT_EQ(online.static_end(), 190u);
  online.push(full.samples[200], out);
  EXPECT_EQ(out.size(), 201u);
  OnlineAnglesOptions bad;
  bad.max_npose_s = 0.5;  // below min_static_s
  EXPECT_THROW(OnlineImuAngles(calibration().sensor, full.rate_hz, fusion_factory(), bad), InputError);
}

TEST(OnlineImuAngles, TheDriversOrientationIsUsedWhereGivenAndTheFusionWhereNot) {
  const SyntheticRecording& rec = recording();
  ImuStream stream = rec.stream;
  // The forearm's driver gives the true orientation, turned by an arbitrary heading of its own world.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()));
  for (std::size_t k = 0; k < stream.samples.size(); ++k)
    stream.samples[k][index(ImuSegment::kForearm)].orientation =
        turn * rec.true_orientation[k][index(ImuSegment::kForearm)];
  OnlineImuAngles online(calibration().sensor, stream.rate_hz);
  const auto out = run_online(stream, online);
  EXPECT_FALSE(online.fused(ImuSegment::kForearm));
  EXPECT_TRUE(online.fused(ImuSegment::kUpperArm));
  EXPECT_TRUE(online.fused(ImuSegment::kThorax));
  // Same as the batch orientations with the driver's quaternion taken as given.
  const auto q = sensor_orientations(stream, online.axes(), fusion_factory());
  for (std::size_t k = 0; k < q.size(); k += 97)
    EXPECT_TRUE(q[k][index(ImuSegment::kForearm)].isApprox(
        (turn * rec.true_orientation[k][index(ImuSegment::kForearm)]).normalized(), 1e-12));
  ASSERT_EQ(out.size(), stream.samples.size());
  EXPECT_TRUE(std::isfinite(out.back().deg[1]));
}

TEST(OnlineImuAngles, ANonFiniteSampleGivesNaNAnglesAndTheStreamGoesOn) {
  const ImuStream& full = recording().stream;
  OnlineImuAngles online(calibration().sensor, full.rate_hz);
  std::vector<OnlineImuAngles::Angles> out;
  const std::size_t bad = full.samples.size() - 100;
  for (std::size_t k = 0; k < full.samples.size(); ++k) {
    SegmentArray<ImuSample> x = full.samples[k];
    if (k == bad)
      x[index(ImuSegment::kUpperArm)].orientation =
          Eigen::Quaterniond(std::numeric_limits<double>::quiet_NaN(), 0, 0, 0);
    ASSERT_NO_THROW(online.push(x, out));
  }
  ASSERT_EQ(out.size(), full.samples.size());
  EXPECT_TRUE(std::isnan(out[bad].deg[0]));
  EXPECT_TRUE(std::isfinite(out[bad + 1].deg[0]));
}

TEST(OnlineImuAngles, ARateThatIsNotPositiveIsAnInputError) {
  EXPECT_THROW(OnlineImuAngles(calibration().sensor, 0.0), InputError);
  EXPECT_THROW(OnlineImuAngles(calibration().sensor, std::numeric_limits<double>::quiet_NaN()), InputError);
}

}  // namespace
}  // namespace rehab::imu
