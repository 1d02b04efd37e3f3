// IMU segment orientations -> the skeleton pose joint_flexion_deg reads -> the four flexion angles.
#include "rehab/imu/kinematics/imu_angles.hpp"

#include <algorithm>
#include <cmath>

#include "rehab/core/error.hpp"
#include "rehab/core/kinematics.hpp"
#include "rehab/imu/kinematics/imu_angles_online.hpp"

namespace rehab::imu {

std::vector<SegmentArray<Eigen::Quaterniond>> sensor_orientations(const ImuStream& stream,
                                                                  const SegmentArray<SensorAxes>& axes,
                                                                  const OrientationSourceFactory& filters,
                                                                  const RestPhaseOptions& rest) {
  require(stream.rate_hz > 0.0, "imu angles: the stream's rate must be > 0");
  // One sample at a time, by the same tracker the online path runs (imu_angles_online.hpp).
  SegmentArray<Eigen::Vector3d> bias;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) bias[s] = axes[s].gyro_bias_rad_s;
  OrientationTracker tracker(bias, stream.rate_hz, filters, rest);
  std::vector<SegmentArray<Eigen::Quaterniond>> out;
  out.reserve(stream.samples.size());
  for (const SegmentArray<ImuSample>& x : stream.samples) out.push_back(tracker.update(x));
  return out;
}

SegmentArray<Eigen::Quaterniond> heading_alignment(const SegmentArray<Eigen::Quaterniond>& orientation_at,
                                                   const SegmentArray<SensorAxes>& axes) {
  SegmentArray<Eigen::Quaterniond> c;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    const Eigen::Vector3d l = orientation_at[s] * axes[s].lateral;
    const double yaw = std::atan2(l.y(), l.x());
    c[s] = Eigen::Quaterniond(Eigen::AngleAxisd(std::atan2(1.0, 0.0) - yaw, Eigen::Vector3d::UnitZ()));
  }
  return c;
}

SkeletonPose pose_from_segments(const SegmentArray<Eigen::Quaterniond>& q,
                                const SegmentArray<SensorAxes>& axes) {
  auto up = [&](ImuSegment s) -> Eigen::Vector3d { return q[index(s)] * axes[index(s)].proximal; };
  SkeletonPose p;
  const Eigen::Vector3d pelvis_left =
      q[index(ImuSegment::kPelvis)] * axes[index(ImuSegment::kPelvis)].lateral;
  p.left_hip = 0.1 * pelvis_left;
  p.right_hip = -0.1 * pelvis_left;
  p.pelvis_top = 0.1 * up(ImuSegment::kPelvis);
  p.pelvis_rotation = q[index(ImuSegment::kPelvis)].toRotationMatrix();
  p.thorax_base = p.pelvis_top;
  p.thorax_top = p.thorax_base + 0.3 * up(ImuSegment::kThorax);
  p.thorax_rotation = q[index(ImuSegment::kThorax)].toRotationMatrix();
  p.arm_shoulder = p.thorax_top;
  p.arm_elbow = p.arm_shoulder - 0.3 * up(ImuSegment::kUpperArm);
  p.arm_wrist = p.arm_elbow - 0.25 * up(ImuSegment::kForearm);
  p.leg_hip = p.left_hip;  // which hip does not change any angle: only segment directions count
  p.leg_knee = p.leg_hip - 0.4 * up(ImuSegment::kThigh);
  p.leg_ankle = p.leg_knee - 0.4 * up(ImuSegment::kShank);
  p.thigh_rotation = q[index(ImuSegment::kThigh)].toRotationMatrix();
  return p;
}

std::vector<std::array<double, 4>> imu_joint_angles(
    const std::vector<SegmentArray<Eigen::Quaterniond>>& orientation, const SegmentArray<SensorAxes>& axes,
    std::size_t align_at) {
  require(align_at < orientation.size(), "imu angles: the heading alignment sample " +
                                             std::to_string(align_at) + " is beyond the recording's " +
                                             std::to_string(orientation.size()) + " samples");
  const SegmentArray<Eigen::Quaterniond> c = heading_alignment(orientation[align_at], axes);
  std::vector<SkeletonPose> poses;
  poses.reserve(orientation.size());
  for (const auto& at : orientation) {
    SegmentArray<Eigen::Quaterniond> aligned;
    for (std::size_t s = 0; s < kImuSegmentCount; ++s) aligned[s] = c[s] * at[s];
    poses.push_back(pose_from_segments(aligned, axes));
  }
  return joint_flexion_deg(poses);
}

}  // namespace rehab::imu
