#include "rehab/core/kinematics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace rehab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// A vector shorter than this fraction of the skeleton's size has no usable direction. Relative, so the
// result does not depend on the length unit (cm, m, Acclaim units).
constexpr double kRelativeTolerance = 1e-9;

// The body's sagittal frame: forward and up, both unit vectors, orthogonal to the lateral axis.
struct SagittalFrame {
  Eigen::Vector3d forward;
  Eigen::Vector3d up;
};

bool is_finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Size of the skeleton, used to decide when a vector is too short to have a direction.
double skeleton_scale(const SkeletonPoints& p) {
  const Eigen::Vector3d segments[] = {
      p.left_hip - p.right_hip,  p.thorax - p.pelvis,    p.arm_elbow - p.arm_shoulder,
      p.arm_wrist - p.arm_elbow, p.leg_knee - p.leg_hip, p.leg_ankle - p.leg_knee,
  };
  double scale = 0.0;
  for (const Eigen::Vector3d& s : segments) {
    if (is_finite(s)) scale = std::max(scale, s.norm());
  }
  return scale;
}

bool has_direction(const Eigen::Vector3d& v, double scale) {
  return is_finite(v) && scale > 0.0 && v.norm() > kRelativeTolerance * scale;
}

// Lateral axis from the hip centres, trunk axis from pelvis to thorax made orthogonal to it. Fails (returns
// false) when either is degenerate, e.g. coincident hips or a trunk lying along the hip line.
bool sagittal_frame(const SkeletonPoints& p, double scale, SagittalFrame* frame) {
  const Eigen::Vector3d lateral_raw = p.left_hip - p.right_hip;
  if (!has_direction(lateral_raw, scale)) return false;
  const Eigen::Vector3d lateral = lateral_raw.normalized();

  const Eigen::Vector3d trunk = p.thorax - p.pelvis;
  if (!is_finite(trunk)) return false;
  const Eigen::Vector3d up_raw = trunk - trunk.dot(lateral) * lateral;
  if (!has_direction(up_raw, scale)) return false;

  frame->up = up_raw.normalized();
  frame->forward = lateral.cross(frame->up);
  return true;
}

// Angle of a segment in the sagittal plane, degrees: 0 hanging down along the trunk, + in front of it.
// NaN when the segment is degenerate or points straight sideways (no sagittal component).
double segment_angle_deg(const Eigen::Vector3d& segment, const SagittalFrame& frame, double scale) {
  if (!has_direction(segment, scale)) return kNaN;
  const double along_forward = segment.dot(frame.forward);
  const double along_down = -segment.dot(frame.up);
  if (std::hypot(along_forward, along_down) <= kRelativeTolerance * segment.norm()) return kNaN;
  return std::atan2(along_forward, along_down) * kRadToDeg;
}

// Wraps an angle difference to (-180, 180] so a joint angle never jumps by 360 degrees.
double wrap_deg(double angle) {
  if (!std::isfinite(angle)) return kNaN;
  double wrapped = std::fmod(angle, 360.0);
  if (wrapped <= -180.0) wrapped += 360.0;
  if (wrapped > 180.0) wrapped -= 360.0;
  return wrapped;
}

}  // namespace

std::array<double, 4> sagittal_flexion_deg(const SkeletonPoints& p) {
  const double scale = skeleton_scale(p);
  SagittalFrame frame;
  if (!sagittal_frame(p, scale, &frame)) return {kNaN, kNaN, kNaN, kNaN};

  const double upper_arm = segment_angle_deg(p.arm_elbow - p.arm_shoulder, frame, scale);
  const double forearm = segment_angle_deg(p.arm_wrist - p.arm_elbow, frame, scale);
  const double thigh = segment_angle_deg(p.leg_knee - p.leg_hip, frame, scale);
  const double shank = segment_angle_deg(p.leg_ankle - p.leg_knee, frame, scale);

  // Elbow flexion brings the forearm in front of the upper arm; knee flexion brings the shank behind the
  // thigh, hence the opposite order of the differences.
  return {wrap_deg(upper_arm), wrap_deg(forearm - upper_arm), wrap_deg(thigh), wrap_deg(thigh - shank)};
}

}  // namespace rehab
