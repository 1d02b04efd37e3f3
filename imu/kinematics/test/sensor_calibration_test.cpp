// Sensor-to-segment calibration: recovers each sensor's segment axes (the drawn mounting), and refuses a
// recording without the N-pose, with a moving N-pose, with a wrong accelerometer unit or without walking.
#include "rehab/imu/kinematics/sensor_calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/imu/kinematics/from_bvh.hpp"
#include "rehab/imu/kinematics/synth.hpp"

namespace rehab::imu {
namespace {

const std::string kWalk = std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_003.bvh";

SyntheticRecording recording() {
  SynthOptions o;
  o.seed = 7;
  return synthesize(skeleton_motion(io::read_bvh_motion(kWalk, {})), o);
}

std::string error_of(const ImuStream& s) {
  try {
    calibrate_sensors(s, {});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SensorCalibration, RecoversEverySensorsSegmentAxes) {
  const SyntheticRecording rec = recording();
  const SensorCalibration cal = calibrate_sensors(rec.stream, {});
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    // The truth: the segment's N-pose axes (P up, L the N-pose's left) in the sensor's coordinates.
    const Eigen::Quaterniond q = rec.true_orientation[cal.static_end - 1][s];
    const Eigen::Vector3d p = q.inverse() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d l = q.inverse() * rec.n_pose_left;
    const double p_err = std::acos(std::min(1.0, p.dot(cal.sensor[s].proximal))) * 180.0 / M_PI;
    const double l_err = std::acos(std::min(1.0, l.dot(cal.sensor[s].lateral))) * 180.0 / M_PI;
    const auto seg = kImuSegments[s];
    EXPECT_LT(p_err, 2.0) << segment_name(seg);  // accelerometer bias (20 mg ~ 1.1 deg)
    // Arm and trunk from clean movements; thigh and shank from walking, where the hip also abducts.
    EXPECT_LT(l_err, seg == ImuSegment::kThigh || seg == ImuSegment::kShank ? 10.0 : 2.0)
        << segment_name(seg);
  }
  EXPECT_GT(cal.walk_start, cal.static_end);
}

TEST(SensorCalibration, GyroBiasComesFromTheNPose) {
  SyntheticRecording rec = recording();
  const Eigen::Vector3d extra(0.01, -0.02, 0.015);
  for (auto& sample : rec.stream.samples) sample[2].gyr_rad_s += extra;
  const SensorCalibration a = calibrate_sensors(recording().stream, {});
  const SensorCalibration b = calibrate_sensors(rec.stream, {});
  EXPECT_LT((b.sensor[2].gyro_bias_rad_s - a.sensor[2].gyro_bias_rad_s - extra).norm(), 1e-9);
}

TEST(SensorCalibration, NoStaticPoseAtTheStartIsRefused) {
  SyntheticRecording rec = recording();
  rec.stream.samples.erase(rec.stream.samples.begin(), rec.stream.samples.begin() + 280);
  EXPECT_NE(error_of(rec.stream).find("must start with the static N-pose"), std::string::npos)
      << error_of(rec.stream);
}

TEST(SensorCalibration, WrongAccelerometerUnitIsRefused) {
  SyntheticRecording rec = recording();
  for (auto& sample : rec.stream.samples) sample[4].acc_m_s2 /= kGravity;  // in g, not m/s^2
  const std::string e = error_of(rec.stream);
  EXPECT_NE(e.find("sensor 'thigh'"), std::string::npos) << e;
  EXPECT_NE(e.find("wrong unit"), std::string::npos) << e;
}

TEST(SensorCalibration, JitteryNPoseIsRefused) {
  SyntheticRecording rec = recording();
  for (std::size_t k = 0; k < 250; ++k) rec.stream.samples[k][1].gyr_rad_s.x() += (k % 2 ? 0.1 : -0.1);
  const std::string e = error_of(rec.stream);
  EXPECT_NE(e.find("not still in the N-pose"), std::string::npos) << e;
}

TEST(SensorCalibration, NoWalkingIsRefused) {
  SyntheticRecording rec = recording();
  rec.stream.samples.resize(rec.walk_start);
  const std::string e = error_of(rec.stream);
  EXPECT_NE(e.find("s of walking"), std::string::npos) << e;
}

TEST(SensorCalibration, ElbowMovementNotAboutOneAxisIsRefused) {
  SyntheticRecording rec = recording();
  // Shake the forearm about all axes while the elbow flexes: no hinge is plausible.
  for (std::size_t k = 300; k < 900; ++k) {
    const double t = static_cast<double>(k) * 0.01;
    rec.stream.samples[k][2].gyr_rad_s +=
        Eigen::Vector3d(3.0 * std::sin(7 * t), 3.0 * std::cos(5 * t), 3.0 * std::sin(3 * t));
  }
  const std::string e = error_of(rec.stream);
  EXPECT_NE(e.find("sensor 'forearm'"), std::string::npos) << e;
}

}  // namespace
}  // namespace rehab::imu

namespace rehab::imu {
namespace {

// A recording without the procedure: the synthetic N-pose (3 s standing), then straight into the 2 s blend
// and the walk (the procedure between cut out: both ends of the cut are the N-pose at rest). The bundled
// walk is ~7 s, so the walk limit is lowered to 4 s here.
SyntheticRecording standing_then_walking() {
  SynthOptions o;
  o.seed = 7;
  SyntheticRecording rec = synthesize(skeleton_motion(io::read_bvh_motion(kWalk, {})), o);
  const auto standing = static_cast<std::ptrdiff_t>(o.static_s * o.rate_hz);
  const auto blend =
      static_cast<std::ptrdiff_t>(rec.walk_start) - static_cast<std::ptrdiff_t>(o.transition_s * o.rate_hz);
  rec.stream.samples.erase(rec.stream.samples.begin() + standing, rec.stream.samples.begin() + blend);
  rec.true_orientation.erase(rec.true_orientation.begin() + standing, rec.true_orientation.begin() + blend);
  return rec;
}

TEST(SensorCalibrationFromWalk, FindsEveryAxisFromStandingAndWalking) {
  const SyntheticRecording rec = standing_then_walking();
  WalkCalibrationLimits walk;
  walk.min_walk_s = 4.0;
  const SensorCalibration cal = calibrate_sensors_from_walk(rec.stream, {}, walk);
  EXPECT_GE(cal.walk_start, cal.static_end);
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    const Eigen::Quaterniond q = rec.true_orientation[cal.static_end - 1][s];
    const Eigen::Vector3d p = q.inverse() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d l = q.inverse() * rec.n_pose_left;
    const double p_err = std::acos(std::min(1.0, p.dot(cal.sensor[s].proximal))) * 180.0 / M_PI;
    const double l_err = std::acos(std::min(1.0, l.dot(cal.sensor[s].lateral))) * 180.0 / M_PI;
    std::printf("%-10s P off %.1f deg, L off %.1f deg\n", std::string(segment_name(kImuSegments[s])).c_str(),
                p_err, l_err);
    EXPECT_LT(p_err, 2.0) << segment_name(kImuSegments[s]);
    // Every sign right (a wrong one is 180 deg off). The axes: within 30 deg, except the upper arm's, whose
    // swing in this walk is small beside its turning about other axes (measured 48 deg off: docs/IMU.md says
    // the --from-walk shoulder is not to be trusted).
    EXPECT_LT(l_err, kImuSegments[s] == ImuSegment::kUpperArm ? 90.0 : 30.0) << segment_name(kImuSegments[s]);
  }
}

TEST(SensorCalibrationFromWalk, RefusesARecordingWithoutEnoughWalking) {
  const SyntheticRecording rec = standing_then_walking();
  try {
    calibrate_sensors_from_walk(rec.stream, {}, {});  // 10 s of walking by default: the walk is ~7 s
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no stretch of walking of at least 10 s"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace rehab::imu
