// Keeps the sensors' headings from drifting apart without a magnetometer, in steady walking. Pure: no clock,
// no I/O, no allocation.
//
// Why: each sensor's heading is its own after the N-pose (imu_angles.hpp); its gyroscope's bias random walk
// turns it, independently of its neighbours, some 30 degrees in 10 minutes, and every joint angle that
// depends on two segments' relative heading drifts with it (docs/IMU.md "The 10-minute drift run": the
// shoulder's mean error moved 4.8-10.4 degrees).
// What is known on a rig: the patient walks straight ahead on a treadmill, so over a few gait cycles the
// horizontal direction of each segment's lateral axis (its flexion axis: the pelvis's and thorax's left,
// the upper arm's, forearm's, thigh's and shank's hinge) keeps the same mean heading relative to the
// segment above it. The corrector measures that mean relative heading (a circular mean, exponentially
// weighted over average_s), takes its value over reference_s of walking as the reference, and
// turns each segment's heading about the vertical, slowly (correction_s), so that its mean relative heading
// stays at the reference. The chain: thorax and thigh on the pelvis, upper arm on the thorax, forearm on the
// upper arm, shank on the thigh; the pelvis keeps its own heading (the room's is never known).
// A real, lasting change of how the patient holds a segment (the arm turned outward for minutes) is taken
// for drift and turned back over correction_s: the correction is for steady walking, and is off in
// HeadingDriftOptions for anything else. A sample whose lateral axis is near vertical (horizontal part
// under min_horizontal), or of a segment that is not moving as in walking (min_speed_rad_s), adds nothing.
//
//   rehab::imu::HeadingDriftCorrector drift(HeadingDriftOptions{}, 100.0);
//   SegmentArray<Eigen::Quaterniond> aligned = ...;       // heading-aligned orientations of one sample
//   drift.correct(aligned, axes);                          // turned in place; the next sample's correction
//   double d = drift.correction_deg(ImuSegment::kUpperArm);  // the turn applied so far
#pragma once

#include <Eigen/Geometry>

#include "rehab/imu/kinematics/imu_types.hpp"
#include "rehab/imu/kinematics/sensor_calibration.hpp"

namespace rehab::imu {

struct HeadingDriftOptions {
  bool enabled = true;
  // The reference: the mean relative headings from reference_start_s after the N-pose's end (past the
  // calibration movements, docs/IMU.md) for reference_s, when walking has begun and the drift is still small.
  double reference_start_s = 20.0;
  double reference_s = 40.0;
  double average_s = 5.0;       // the mean relative heading: over about this long (several gait cycles)
  double correction_s = 10.0;   // time constant of the turn toward the reference
  double min_horizontal = 0.5;  // a lateral axis counts when its horizontal part is at least this (unit)
  // Only while walking: a segment pair counts when the child turns at least this fast on average over
  // about speed_average_s (an arm swings at 1-3 rad/s). Standing, the arm's heading on the thorax is not its
  // walking one (it is the N-pose's, some 30 degrees off on the bundled walks), and a pause must not be
  // corrected.
  double min_speed_rad_s = 0.3;
  double speed_average_s = 1.0;
};

// Throws InputError naming the field for a time that is not > 0 or a min_horizontal outside (0, 1).
void check_heading_drift_options(const HeadingDriftOptions& options);

class HeadingDriftCorrector final {
 public:
  // Throws as check_heading_drift_options, and for a rate that is not > 0.
  HeadingDriftCorrector(HeadingDriftOptions options, double rate_hz);

  // Turns each segment of `aligned` (one sample, heading-aligned) by its correction, then updates the
  // corrections from the corrected sample.
  void correct(SegmentArray<Eigen::Quaterniond>& aligned, const SegmentArray<SensorAxes>& axes);

  double correction_deg(ImuSegment s) const;
  // The mean relative heading of `s` on its parent (degrees; 0 for the pelvis).
  double relative_heading_deg(ImuSegment s) const;
  bool reference_taken() const { return samples_ >= reference_end_; }
  const HeadingDriftOptions& options() const { return options_; }

 private:
  HeadingDriftOptions options_;
  double dt_;
  double average_weight_, speed_weight_, correction_gain_;
  std::size_t samples_ = 0, reference_begin_, reference_end_;
  SegmentArray<double> correction_rad_{};
  SegmentArray<double> speed_rad_s_{};           // exponentially weighted angular speed
  SegmentArray<Eigen::Quaterniond> previous_{};  // the last sample, before its correction
  bool have_previous_ = false;
  SegmentArray<Eigen::Vector2d> mean_{};       // exponentially weighted unit vectors of the relative heading
  SegmentArray<Eigen::Vector2d> reference_{};  // their sum over the reference stretch
};

}  // namespace rehab::imu
