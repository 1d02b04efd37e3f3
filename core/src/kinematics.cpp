#include "rehab/core/kinematics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace rehab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// A vector shorter than this fraction of the skeleton's size (or, with no size at hand, than this fraction
// of the vector it is a part of) has no usable direction. Relative, so no length unit is assumed.
constexpr double kRelativeTolerance = 1e-9;

const Eigen::Vector3d kNaNVector(kNaN, kNaN, kNaN);
const SegmentAxes kNaNAxes{kNaNVector, kNaNVector, kNaNVector};

bool is_finite(const SegmentAxes& axes) {
  return axes.anterior.allFinite() && axes.left.allFinite() && axes.proximal.allFinite();
}

// Size of the skeleton, used to decide when a segment is too short to have a direction.
double skeleton_scale(const SkeletonPose& p) {
  const Eigen::Vector3d segments[] = {
      p.left_hip - p.right_hip,
      p.thorax_top - p.thorax_base,
      p.arm_elbow - p.arm_shoulder,
      p.arm_wrist - p.arm_elbow,
      p.leg_knee - p.leg_hip,
      p.leg_ankle - p.leg_knee,
      p.pelvis_top - 0.5 * (p.left_hip + p.right_hip),
  };
  double scale = 0.0;
  for (const Eigen::Vector3d& s : segments) {
    if (s.allFinite()) scale = std::max(scale, s.norm());
  }
  return scale;
}

// `v`, or NaN when it is too short for the skeleton to have a direction (coincident joints).
Eigen::Vector3d segment(const Eigen::Vector3d& v, double scale) {
  return v.allFinite() && scale > 0.0 && v.norm() > kRelativeTolerance * scale ? v : kNaNVector;
}

bool rotation_is_finite(const Eigen::Matrix3d& r) { return r.allFinite(); }

// The pelvis's lateral axis in a segment's own coordinates, averaged over the poses where both are known.
Eigen::Vector3d mean_local_lateral(const std::vector<SkeletonPose>& poses,
                                   const std::vector<SegmentAxes>& pelvis,
                                   Eigen::Matrix3d SkeletonPose::*rotation) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Matrix3d& r = poses[i].*rotation;
    if (!is_finite(pelvis[i]) || !rotation_is_finite(r)) continue;
    sum += r.transpose() * pelvis[i].left;
  }
  return sum.norm() > 0.0 ? Eigen::Vector3d(sum.normalized()) : kNaNVector;
}

// The knee's hinge axis in the thigh's own coordinates: the sum over poses of thigh x shank (which points
// left for knee flexion and has the length of the bend's sine, so a straight knee adds nothing). NaN when
// the knee never bends enough to tell.
Eigen::Vector3d knee_hinge_in_thigh(const std::vector<SkeletonPose>& poses,
                                    const std::vector<double>& scale) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double lengths = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const SkeletonPose& p = poses[i];
    const Eigen::Vector3d thigh = segment(p.leg_knee - p.leg_hip, scale[i]).normalized();
    const Eigen::Vector3d shank = segment(p.leg_ankle - p.leg_knee, scale[i]).normalized();
    if (!thigh.allFinite() || !shank.allFinite() || !rotation_is_finite(p.thigh_rotation)) continue;
    sum += p.thigh_rotation.transpose() * thigh.cross(shank);
    lengths += 1.0;
  }
  constexpr double kLeastMeanBend = 1e-3;  // radians: below this the hinge direction is noise
  return lengths > 0.0 && sum.norm() > kLeastMeanBend * lengths ? Eigen::Vector3d(sum.normalized())
                                                                : kNaNVector;
}

// The pelvis's axes in every pose, by the first rule of kinematics.hpp that applies to the whole trial.
std::vector<SegmentAxes> pelvis_axes(const std::vector<SkeletonPose>& poses, const std::vector<double>& scale,
                                     const Eigen::Vector3d* up_at_rest) {
  constexpr double kLeastRootHeight = 0.05;  // of the hip width
  std::vector<Eigen::Vector3d> lateral(poses.size()), up(poses.size());
  bool root_above_hips = true;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const SkeletonPose& p = poses[i];
    lateral[i] = segment(p.left_hip - p.right_hip, scale[i]);
    up[i] = segment(p.pelvis_top - 0.5 * (p.left_hip + p.right_hip), scale[i]);
    if (!lateral[i].allFinite()) continue;
    const Eigen::Vector3d l = lateral[i].normalized();
    const Eigen::Vector3d above =
        up[i].allFinite() ? Eigen::Vector3d(up[i] - up[i].dot(l) * l) : Eigen::Vector3d::Zero();
    root_above_hips = root_above_hips && above.norm() >= kLeastRootHeight * lateral[i].norm();
  }
  if (up_at_rest != nullptr || !root_above_hips) {
    Eigen::Vector3d local = up_at_rest != nullptr ? *up_at_rest : Eigen::Vector3d::Zero();
    if (up_at_rest == nullptr) {
      for (std::size_t i = 0; i < poses.size(); ++i) {
        const Eigen::Vector3d trunk = segment(poses[i].thorax_top - poses[i].pelvis_top, scale[i]);
        if (trunk.allFinite() && rotation_is_finite(poses[i].pelvis_rotation))
          local += poses[i].pelvis_rotation.transpose() * trunk.normalized();
      }
    }
    for (std::size_t i = 0; i < poses.size(); ++i) up[i] = poses[i].pelvis_rotation * local;
  }
  std::vector<SegmentAxes> axes(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) axes[i] = segment_axes(up[i], lateral[i]);
  return axes;
}

}  // namespace

SegmentAxes segment_axes(const Eigen::Vector3d& proximal, const Eigen::Vector3d& left) {
  if (!proximal.allFinite() || !left.allFinite() || proximal.norm() == 0.0) return kNaNAxes;
  const Eigen::Vector3d p = proximal.normalized();
  const Eigen::Vector3d lateral = left - left.dot(p) * p;
  if (!(lateral.norm() > kRelativeTolerance * left.norm())) return kNaNAxes;
  const Eigen::Vector3d l = lateral.normalized();
  return {l.cross(p), l, p};
}

double flexion_in_deg(const SegmentAxes& parent, const Eigen::Vector3d& distal) {
  if (!is_finite(parent) || !distal.allFinite() || distal.norm() == 0.0) return kNaN;
  const double forward = distal.dot(parent.anterior);
  const double down = -distal.dot(parent.proximal);
  if (std::hypot(forward, down) <= kRelativeTolerance * distal.norm()) return kNaN;
  return std::atan2(forward, down) * kRadToDeg;
}

double included_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (!a.allFinite() || !b.allFinite() || a.norm() == 0.0 || b.norm() == 0.0) return kNaN;
  // atan2 of |a x b| and a.b keeps full precision near 0 and 180 degrees, where acos does not.
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

std::vector<std::array<double, 4>> joint_flexion_deg(const std::vector<SkeletonPose>& poses,
                                                     const Eigen::Vector3d* pelvis_up_at_rest) {
  std::vector<double> scale(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) scale[i] = skeleton_scale(poses[i]);
  const std::vector<SegmentAxes> pelvis = pelvis_axes(poses, scale, pelvis_up_at_rest);
  // The hinge's sign from the pelvis's side: a knee that mostly hyperextends must not flip its frame.
  const Eigen::Vector3d thigh_pelvis_lateral =
      mean_local_lateral(poses, pelvis, &SkeletonPose::thigh_rotation);
  Eigen::Vector3d thigh_lateral = knee_hinge_in_thigh(poses, scale);
  if (!thigh_lateral.allFinite()) {
    thigh_lateral = thigh_pelvis_lateral;
  } else if (thigh_lateral.dot(thigh_pelvis_lateral) < 0.0) {
    thigh_lateral = -thigh_lateral;
  }
  const Eigen::Vector3d thorax_lateral = mean_local_lateral(poses, pelvis, &SkeletonPose::thorax_rotation);

  std::vector<std::array<double, 4>> angles(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const SkeletonPose& p = poses[i];
    const Eigen::Vector3d thigh = segment(p.leg_knee - p.leg_hip, scale[i]);
    const Eigen::Vector3d shank = segment(p.leg_ankle - p.leg_knee, scale[i]);
    const Eigen::Vector3d upper_arm = segment(p.arm_elbow - p.arm_shoulder, scale[i]);
    const Eigen::Vector3d forearm = segment(p.arm_wrist - p.arm_elbow, scale[i]);
    const SegmentAxes thigh_axes = segment_axes(-thigh, p.thigh_rotation * thigh_lateral);
    const SegmentAxes thorax_axes =
        segment_axes(segment(p.thorax_top - p.thorax_base, scale[i]), p.thorax_rotation * thorax_lateral);
    angles[i] = {flexion_in_deg(thorax_axes, upper_arm), included_angle_deg(upper_arm, forearm),
                 flexion_in_deg(pelvis[i], thigh), -flexion_in_deg(thigh_axes, shank)};
  }
  return angles;
}

}  // namespace rehab
