#include "mvn_angles.hpp"

#include "rehab/imu/kinematics/imu_angles_online.hpp"

namespace rehab::components {

std::optional<std::array<double, 4>> mvn_segment_angles(const mvn::MvnSample& sample, Side side) {
  imu::SegmentArray<Eigen::Quaterniond> q;
  imu::SegmentArray<imu::SensorAxes> axes;  // P = z, L = y: MVN's segment frames
  for (std::size_t s = 0; s < imu::kImuSegmentCount; ++s) {
    const mvn::SegmentPose* pose = sample.pose(mvn::segment_id(imu::kImuSegments[s], side));
    if (pose == nullptr) return std::nullopt;
    q[s] = pose->orientation.normalized();
  }
  return imu::imu_joint_angles_at(q, axes);
}

std::optional<std::array<double, 4>> mvn_joint_angles(const mvn::MvnSample& sample, Side side) {
  auto flexion = [&](std::uint32_t parent, std::uint32_t child) -> std::optional<double> {
    for (const mvn::JointAngle& j : sample.joints)
      if (j.parent_segment() == parent && j.child_segment() == child) return j.rotation_deg.z();
    return std::nullopt;
  };
  using imu::ImuSegment;
  const std::uint32_t upper_arm = mvn::segment_id(ImuSegment::kUpperArm, side);
  const std::uint32_t forearm = mvn::segment_id(ImuSegment::kForearm, side);
  const std::uint32_t pelvis = mvn::segment_id(ImuSegment::kPelvis, side);
  const std::uint32_t thigh = mvn::segment_id(ImuSegment::kThigh, side);
  const std::uint32_t shank = mvn::segment_id(ImuSegment::kShank, side);
  // MVN numbers each shoulder (clavicle) segment just before its upper arm: 8 / 12.
  const auto shoulder = flexion(upper_arm - 1, upper_arm);
  const auto elbow = flexion(upper_arm, forearm);
  const auto hip = flexion(pelvis, thigh);
  const auto knee = flexion(thigh, shank);
  if (!shoulder || !elbow || !hip || !knee) return std::nullopt;
  return std::array<double, 4>{*shoulder, *elbow, *hip, *knee};
}

}  // namespace rehab::components
