// The sensor bridge's mvn source (source.kind mvn): the rig's four angles from one decoded Xsens MVN sample
// (components/mvn), pure. Type 02 (segment quaternions): the same per-sample definition as the imu source
// and `rehab imu angles` (imu_joint_angles_at, imu_angles_online.hpp), MVN's segment frames taken as the
// calibrated axes (MVN calibrates its segments to x forward, y left, z up in its N-pose, all in one world:
// no heading alignment). Type 20 (joint angles): MVN's own flexion/extension, the z rotation of jShoulder
// (shoulder -> upper arm: MVN's shoulder joint is relative to its clavicle segment, not the thorax),
// jElbow, jHip and jKnee of the driving arm and the driven leg.
//
//   std::optional<std::array<double, 4>> a = rehab::components::mvn_segment_angles(sample, side);
//   if (!a) ...;  // a segment of the rig's six is missing from the sample
#pragma once

#include <array>
#include <optional>

#include "rehab/core/trial.hpp"
#include "rehab/mvn/mvn_decoder.hpp"

namespace rehab::components {

// Shoulder, elbow, hip, knee (degrees, Channel order); nullopt when a segment (joint) is not in the sample.
std::optional<std::array<double, 4>> mvn_segment_angles(const mvn::MvnSample& sample, Side side);
std::optional<std::array<double, 4>> mvn_joint_angles(const mvn::MvnSample& sample, Side side);

}  // namespace rehab::components
