// Joint flexion angles as an exoskeleton measures them: each distal segment in its proximal segment's
// anatomical frame (ISB recommendations, Plug-in Gait's segment axes), from the forward kinematics of a
// BVH or ASF/AMC skeleton.
//
//   std::vector<rehab::SkeletonPose> poses = ...;   // one per frame: joint points + two segment rotations
//   std::vector<std::array<double, 4>> a = rehab::joint_flexion_deg(poses);  // shoulder, elbow, hip, knee
//
//   // One joint, given the proximal segment's axes (how the Plug-in Gait reference test uses it):
//   rehab::SegmentAxes pelvis = rehab::segment_axes(pelp - pelo, pell - pelo);
//   double hip = rehab::flexion_in_deg(pelvis, knee_centre - hip_centre);
//
// Definitions (docs/ANGLES.md), every frame orthonormal with A = anterior, L = left, P = proximal (up the
// segment), A = L x P as in Plug-in Gait:
//   flexion of a distal direction d in a frame  = atan2(d.A, -d.P)   0 = along -P, + = towards A
//   hip      = flexion of (knee - hip) in the pelvis frame                           + thigh forward
//   knee     = - flexion of (ankle - knee) in the thigh frame                       + shank behind the thigh
//   shoulder = flexion of (elbow - shoulder) in the thorax frame                     + arm forward
//   elbow    = 3-D angle between (elbow - shoulder) and (wrist - elbow), 0..180      + bent
// Degenerate geometry gives NaN for the angles it affects, never an arbitrary number.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace rehab {

// A segment's anatomical axes, unit and orthogonal (all NaN when they could not be built).
struct SegmentAxes {
  Eigen::Vector3d anterior;
  Eigen::Vector3d left;
  Eigen::Vector3d proximal;
};

// Axes with P along `proximal` exactly, L the part of `left` orthogonal to it, A = L x P. NaN axes when
// either direction is degenerate or they are parallel.
SegmentAxes segment_axes(const Eigen::Vector3d& proximal, const Eigen::Vector3d& left);

// Flexion (degrees) of a segment pointing along `distal` in the frame `parent`: its angle in the parent's
// sagittal plane (A, P), 0 hanging along -P, + towards A. This is the first angle of Plug-in Gait's
// flexion-first Cardan sequence. NaN when `distal` is degenerate or points along L.
double flexion_in_deg(const SegmentAxes& parent, const Eigen::Vector3d& distal);

// Angle between two directions, degrees in [0, 180]; NaN when either is degenerate.
double included_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// One frame of a skeleton's forward kinematics: global joint points (any length unit, any global axes)
// and the global rotations of the segments whose lateral axis the points alone do not fix.
struct SkeletonPose {
  Eigen::Vector3d
      pelvis_top;  // a point rigid with the pelvis above the hip centres (root, first spine joint)
  Eigen::Vector3d left_hip, right_hip;                 // hip joint centres
  Eigen::Vector3d thorax_base, thorax_top;             // the thorax segment's lower and upper joints
  Eigen::Vector3d arm_shoulder, arm_elbow, arm_wrist;  // the driving arm
  Eigen::Vector3d leg_hip, leg_knee, leg_ankle;        // the driven leg
  Eigen::Matrix3d pelvis_rotation;  // global rotation carrying the pelvis (the hip centres, pelvis_top)
  Eigen::Matrix3d thorax_rotation;  // global rotation carrying the thorax segment (thorax_base -> top)
  Eigen::Matrix3d thigh_rotation;   // global rotation carrying the thigh (leg_hip -> leg_knee)
};

// Shoulder, elbow, hip, knee flexion in degrees (Channel order), one per pose. Frames per pose:
//   pelvis: L = left_hip - right_hip,     P = see below
//   thigh:  P = leg_hip - leg_knee,       L = thigh_rotation * h
//   thorax: P = thorax_top - thorax_base, L = thorax_rotation * l
// The pelvis's P axis, rigid with the pelvis in every case (so trunk lean never adds to the hip):
//   - `pelvis_up_at_rest` given (a skeleton whose rest pose is standing, as ASF's is by the Acclaim
//     convention): pelvis_rotation * pelvis_up_at_rest;
//   - else pelvis_top - mid-hip, when pelvis_top sits above the hip line by at least 5 % of the hip width
//     in every pose (a BVH root or first spine joint);
//   - else pelvis_rotation * u, u the trunk axis (thorax_top - pelvis_top) in the pelvis's own
//     coordinates averaged over the trial (the trial's mean trunk posture counts as upright).
// h is the knee's hinge axis in the thigh's own coordinates, found over the trial (the mean of
// thigh x shank, the axis the knee bends about; PiG aligns the thigh's L with the knee axis too); for a
// knee that never bends, the pelvis's lateral axis as for the thorax. l is the pelvis's lateral axis in
// the thorax's own coordinates averaged over the trial: the trial's mean trunk twist counts as neutral.
// A pose whose points are not finite gives NaN.
std::vector<std::array<double, 4>> joint_flexion_deg(const std::vector<SkeletonPose>& poses,
                                                     const Eigen::Vector3d* pelvis_up_at_rest = nullptr);

}  // namespace rehab
