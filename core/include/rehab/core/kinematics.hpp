// Sagittal-plane flexion angles from global joint positions (forward kinematics output of BVH/ASF-AMC).
//
//   rehab::SkeletonPoints p = ...;                 // one frame, any length unit, any global axes
//   std::array<double, 4> a = rehab::sagittal_flexion_deg(p);   // shoulder, elbow, hip, knee
//
// Definitions (documented in docs/ANGLES.md):
//   lateral axis  L = unit(left_hip - right_hip)
//   trunk axis    U = unit(thorax - pelvis), made orthogonal to L
//   forward axis  F = L x U                         (points where the body faces)
//   segment angle theta(v) = atan2(v.F, -v.U)      (0 = hanging along the trunk, + = in front)
//   shoulder = theta(elbow - shoulder)              flexion +, extension -
//   elbow    = theta(wrist - elbow) - theta(elbow - shoulder)   flexion +
//   hip      = theta(knee - hip)                    flexion +, extension -
//   knee     = theta(knee - hip) - theta(ankle - knee)          flexion + (shank behind thigh)
// Differences are wrapped to (-180, 180]. Angles are projections on the body's sagittal plane, so they are
// close to, but not the same as, Plug-in Gait's Euler angles.
#pragma once

#include <Eigen/Core>
#include <array>

namespace rehab {

struct SkeletonPoints {
  Eigen::Vector3d pelvis;    // root / mid-hip
  Eigen::Vector3d thorax;    // upper trunk (chest or neck base)
  Eigen::Vector3d left_hip;  // hip joint centres: give the lateral axis
  Eigen::Vector3d right_hip;
  Eigen::Vector3d arm_shoulder, arm_elbow, arm_wrist;  // the driving arm
  Eigen::Vector3d leg_hip, leg_knee, leg_ankle;        // the driven leg
};

// Shoulder, elbow, hip, knee flexion in degrees, in Channel order. Degenerate geometry (coincident
// points) gives NaN for the affected angle rather than an arbitrary number.
std::array<double, 4> sagittal_flexion_deg(const SkeletonPoints& points);

}  // namespace rehab
