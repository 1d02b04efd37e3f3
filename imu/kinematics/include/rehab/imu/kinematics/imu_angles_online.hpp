// Joint angles from IMU samples one sample at a time: the one code path of `rehab imu angles` (offline,
// the bag fed sample by sample) and the sensor bridge's `source.kind: imu` (live). Pure: no clock, no I/O,
// no exceptions after construction (real-time path: a bad sample gives NaN angles, never a throw).
//
//   rehab::imu::OnlineImuAngles angles(calibration_axes, 100.0);      // rate: the calibration file's
//   std::vector<rehab::imu::OnlineImuAngles::Angles> out;
//   angles.push(sample_of_all_six_sensors, out);   // appends every sample whose angles are known now
//   angles.finish(out);                            // end of the recording (a recording that never moved)
//
// Phases:
//   n_pose    the recording's first seconds are the static N-pose (docs/IMU.md): samples are held while
//             every sensor stays within CalibrationLimits::static_gyro_threshold_rad_s of its first
//             quarter second's mean rate (find_static_pose_end, sensor_calibration.hpp, in one pass). The
//             first sample that moves ends it: the N-pose's mean rates become the gyro biases, the held
//             samples go through the orientation filters, each sensor's heading is aligned at the N-pose's
//             end (alignment_sample()), and the angles of every held sample come out at once.
//             A pose shorter than min_static_s is refused (npose_refusals(), last_refusal()) and the
//             search starts again with the next sample; one still for max_npose_s is taken as ended
//             there (the held samples are bounded).
//   tracking  one sample in, its angles out; the headings kept from drifting apart (heading_drift.hpp).
//
// The angles are joint_flexion_deg's definitions (core/kinematics.hpp) on the pose pose_from_segments
// builds, per sample: the lateral axes the batch function averages over a whole trial (the thorax's, the
// knee's hinge in the thigh) are the sensor calibration's instead, which a live stream has from its start.
// imu_joint_angles (imu_angles.hpp, the batch form) stays for the accuracy tables; the two differ by the
// trial mean against the calibrated axis (imu_angles_online_test.cpp measures it).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rehab/imu/kinematics/heading_drift.hpp"
#include "rehab/imu/kinematics/imu_angles.hpp"
#include "rehab/imu/kinematics/imu_types.hpp"
#include "rehab/imu/kinematics/orientation_source.hpp"
#include "rehab/imu/kinematics/sensor_calibration.hpp"

namespace rehab::imu {

// sensor_orientations (imu_angles.hpp) one sample at a time: each sensor's orientation, the driver's where
// the sample has one, else its filter's on the bias-corrected gyro, the biases re-estimated in whole-body
// rest phases (RestPhaseOptions) over a sliding window of the last samples.
class OrientationTracker final {
 public:
  OrientationTracker(const SegmentArray<Eigen::Vector3d>& initial_bias, double rate_hz,
                     const OrientationSourceFactory& filters, const RestPhaseOptions& rest = {});
  SegmentArray<Eigen::Quaterniond> update(const SegmentArray<ImuSample>& x);
  // Whether the last sample's orientation of `segment` came from the rig's fusion (the driver gave none).
  bool fused(ImuSegment segment) const { return fused_[index(segment)]; }
  const SegmentArray<Eigen::Vector3d>& bias() const { return bias_; }

 private:
  double dt_;
  RestPhaseOptions rest_;
  std::size_t window_;
  SegmentArray<std::unique_ptr<OrientationSource>> source_;
  SegmentArray<Eigen::Vector3d> bias_;
  SegmentArray<bool> fused_{};
  std::deque<SegmentArray<Eigen::Vector3d>> recent_;  // the last window_ gyro samples, oldest first
};

// Shoulder, elbow, hip, knee flexion (degrees, Channel order) of one sample of heading-aligned segment
// orientations, the lateral axes from the calibration (see the banner).
std::array<double, 4> imu_joint_angles_at(const SegmentArray<Eigen::Quaterniond>& aligned,
                                          const SegmentArray<SensorAxes>& axes);

struct OnlineAnglesOptions {
  RestPhaseOptions rest;
  CalibrationLimits limits;
  // A still pose held this long is taken as ended here: the held samples stay bounded (sensors lying on a
  // table for an hour are not buffered), and tracking starts.
  double max_npose_s = 60.0;
  // The sensors' relative headings kept from drifting in steady walking (heading_drift.hpp), from the
  // N-pose's end on.
  HeadingDriftOptions heading;
};

class OnlineImuAngles final {
 public:
  enum class Phase { kNPose, kTracking };
  struct Angles {
    std::size_t sample = 0;  // index of the sample since the first pushed
    std::array<double, 4> deg{};
  };

  // `calibrated`: the sensor calibration's axes (their gyro biases are replaced by the N-pose's);
  // `rate_hz`: the sensors' rate. Throws InputError on a rate <= 0 (construction only).
  OnlineImuAngles(const SegmentArray<SensorAxes>& calibrated, double rate_hz,
                  OrientationSourceFactory filters = fusion_factory(), OnlineAnglesOptions options = {});

  void push(const SegmentArray<ImuSample>& x, std::vector<Angles>& out);
  // The recording ended: a still-held N-pose that is long enough is taken as ended here (as offline).
  void finish(std::vector<Angles>& out);

  Phase phase() const { return phase_; }
  std::size_t samples_pushed() const { return pushed_; }
  // The index of the next sample whose angles will come out (the first held one in the N-pose).
  std::size_t next_output_sample() const { return phase_ == Phase::kNPose ? held_from_ : pushed_; }
  // The sample the headings were aligned at (the N-pose's end - 1), once tracking.
  std::size_t alignment_sample() const { return alignment_; }
  std::size_t static_end() const { return static_end_; }  // samples [npose_start, static_end) gave the bias
  // The axes in use (the N-pose's biases), once tracking.
  const SegmentArray<SensorAxes>& axes() const { return axes_; }
  std::uint64_t npose_refusals() const { return refusals_; }
  const std::string& last_refusal() const { return last_refusal_; }
  // Per segment: the last sample's orientation came from the rig's fusion (not the driver's).
  bool fused(ImuSegment segment) const { return tracker_ && tracker_->fused(segment); }
  // The heading drift corrector, once tracking.
  const HeadingDriftCorrector* heading_drift() const { return drift_ ? &*drift_ : nullptr; }

 private:
  bool still(const SegmentArray<ImuSample>& x) const;
  void take_reference(std::size_t n);
  // Ends the N-pose at held sample `end` (exclusive), when long enough; false: refused.
  bool end_npose(std::size_t end, std::vector<Angles>& out);

  SegmentArray<SensorAxes> calibrated_, axes_;
  double rate_hz_;
  OrientationSourceFactory filters_;
  OnlineAnglesOptions options_;
  std::size_t min_samples_, ref_n_, max_held_;

  Phase phase_ = Phase::kNPose;
  std::size_t pushed_ = 0;
  std::size_t held_from_ = 0;  // sample index of held_[0]
  std::vector<SegmentArray<ImuSample>> held_;
  std::optional<SegmentArray<Eigen::Vector3d>> reference_;
  std::size_t scanned_ = 0;  // held samples judged still
  std::size_t static_end_ = 0, alignment_ = 0;
  std::optional<OrientationTracker> tracker_;
  std::optional<HeadingDriftCorrector> drift_;
  SegmentArray<Eigen::Quaterniond> heading_;
  std::uint64_t refusals_ = 0;
  std::string last_refusal_;
};

}  // namespace rehab::imu
