// Sensor-to-segment calibration from a recorded stretch: a static N-pose (standing, arms hanging, palms
// in), then a few elbow flexions (upper arm still), a few arm swings (elbow straight, forward first), a
// few bows from the hips (arms hanging, forward first), then some steps of walking. From it, per sensor: the
// gyroscope bias, the segment's proximal axis P (gravity in the N-pose) and lateral axis L (the flexion axis
// of the functional movement) in the sensor's own coordinates. A calibration whose residuals are implausible
// is refused.
//
//   rehab::imu::SensorCalibration cal = rehab::imu::calibrate_sensors(stream, {});   // throws InputError
//   // A recording without the procedure (quiet standing, then walking), sensors with their own orientation:
//   rehab::imu::SensorCalibration w = rehab::imu::calibrate_sensors_from_walk(stream, {}, {});
//   Eigen::Quaterniond q = cal.sensor[index(rehab::imu::ImuSegment::kForearm)].sensor_to_segment();
//
// Which movement gives L (the sign from the movement's known direction):
//   upper arm  arm swing (shoulder flexion axis; the first swing goes forward)
//   forearm    elbow flexion (the hinge; the elbow can only flex from straight)
//   thorax     the bow (trunk flexion axis; the bow goes forward first)
//   pelvis     the bow (the pelvis tilts with the trunk)
//   thigh      walking (principal axis of the thigh's rate)
//   shank      walking (likewise); the signs of both from the knee, which does not hyperextend
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <utility>
#include <vector>

#include "rehab/imu/kinematics/imu_types.hpp"
#include "rehab/imu/kinematics/orientation_source.hpp"

namespace rehab::imu {

struct SensorAxes {
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d proximal = Eigen::Vector3d::UnitZ();  // segment P in sensor coordinates (unit)
  Eigen::Vector3d lateral = Eigen::Vector3d::UnitY();   // segment L in sensor coordinates, orthogonal to P
  // Residuals the calibration judged (reported in the calibration file).
  double static_gyro_rms_dps = 0.0;  // gyro spread in the N-pose after removing the bias
  double gravity_error_m_s2 = 0.0;   // | |mean acc| - g | in the N-pose
  double axis_planarity = 0.0;       // sqrt(lambda2 / lambda1) of the movement's angular rate; 0 = one axis
  double axis_off_orthogonal_deg = 0.0;  // how far the movement's axis was from orthogonal to P
  std::size_t movement_samples = 0;      // samples the axis came from

  // Rotation taking sensor coordinates to the segment's (A, L, P) coordinates.
  Eigen::Quaterniond sensor_to_segment() const;
};

struct CalibrationLimits {
  double min_static_s = 1.0;
  double static_gyro_threshold_rad_s = 0.15;  // the N-pose ends where any sensor turns faster
  double max_static_gyro_rms_dps = 1.0;
  double max_gravity_error_m_s2 = 0.6;
  double max_axis_planarity = 0.7;
  double max_axis_off_orthogonal_deg = 25.0;
  double moving_rad_s = 0.7;  // a segment moving in a functional movement
  double still_rad_s = 0.35;  // the upper arm holding still during elbow flexions
  std::size_t min_movement_samples = 50;
  double min_walk_s = 3.0;  // walking after the arm movements, for the leg sensors
};

struct SensorCalibration {
  double rate_hz = 0.0;
  std::size_t static_end = 0;  // samples [0, static_end) are the N-pose
  std::size_t walk_start = 0;  // first sample of walking (the thigh moving)
  std::size_t walk_end = 0;    // one past the walking the leg axes came from (the stream's end by default)
  SegmentArray<SensorAxes> sensor;
};

// What calibrate_sensors_from_walk needs beyond CalibrationLimits.
struct WalkCalibrationLimits {
  double min_walk_s = 10.0;       // the longest walking stretch must be at least this long
  double max_stride_gap_s = 1.5;  // walking: the thigh turns fast at least this often
  double swing_window_s = 0.25;   // the limbs' rates are averaged over this before their axis is found
  // Thorax and pelvis: sqrt(l2 / l1) of their horizontal acceleration in walking must be below this (a
  // forward direction stands out).
  double max_trunk_acc_planarity = 0.9;
};

// The N-pose at the start of `stream`: samples [0, end) where no sensor turns faster than the limit.
// Throws InputError when shorter than limits.min_static_s.
std::size_t find_static_pose_end(const ImuStream& stream, const CalibrationLimits& limits);

// The first sample from `from` on where the thigh turns faster than limits.moving_rad_s (its bias
// removed): where walking starts. stream.samples.size() when it never does.
std::size_t find_walk_start(const ImuStream& stream, const SegmentArray<SensorAxes>& axes, std::size_t from,
                            const CalibrationLimits& limits);

// Throws InputError naming the sensor and the residual when a step fails or a residual is implausible.
SensorCalibration calibrate_sensors(const ImuStream& stream, const CalibrationLimits& limits,
                                    const OrientationSourceFactory& filters = fusion_factory());

// The longest stretch [first, second) of walking from `from` on: the thigh (its bias removed) turns faster
// than limits.moving_rad_s at least every max_stride_gap_s. {size, size} when there is none.
std::pair<std::size_t, std::size_t> find_longest_walk(const ImuStream& stream,
                                                      const SegmentArray<SensorAxes>& axes, std::size_t from,
                                                      const CalibrationLimits& limits,
                                                      const WalkCalibrationLimits& walk);

// Calibration of a recording without the functional movements (the qmt example: quiet standing, then
// walking, no magnetometer needed):
//   - the standing stretch at the start (find_static_pose_end): gyro bias and P, as in the N-pose;
//   - the longest walking stretch (find_longest_walk): L of the thigh, shank, upper arm and forearm as the
//     principal axis of each one's angular rate (leg and arm swing about their flexion axes);
//   - thorax and pelvis, which barely flex in walking: their forward axis A from their acceleration (the
//     body speeds up and slows down along it at every step), L = P x A;
//   - the signs: thigh and shank from the knee (as calibrate_sensors); the pelvis so that the hip flexes
//     more than it extends; the thorax so that its forward acceleration goes with the pelvis's; the forearm
//     so that, the elbow bent, it points forward in the thorax's frame; the upper arm so that the elbow
//     flexes.
// Refused (InputError naming the sensor and the figure) besides calibrate_sensors' checks: no walking
// stretch of walk.min_walk_s, a trunk acceleration without a main direction.
SensorCalibration calibrate_sensors_from_walk(const ImuStream& stream, const CalibrationLimits& limits,
                                              const WalkCalibrationLimits& walk,
                                              const OrientationSourceFactory& filters = fusion_factory());

}  // namespace rehab::imu
