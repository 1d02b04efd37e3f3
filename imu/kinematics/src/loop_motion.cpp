// The looped walk of rehab/imu/kinematics/loop_motion.hpp.
#include "rehab/imu/kinematics/loop_motion.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "rehab/core/error.hpp"

namespace rehab::imu {

namespace {

double angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / 3.14159265358979323846;
}

// The file's axis nearest to the mean trunk direction (hip centres to the thorax top), as synthesize
// finds it.
Eigen::Vector3d up_axis(const SkeletonMotion& walk) {
  Eigen::Vector3d trunk = Eigen::Vector3d::Zero();
  for (const SkeletonPose& p : walk.poses) {
    const Eigen::Vector3d d = p.thorax_top - 0.5 * (p.left_hip + p.right_hip);
    if (d.allFinite() && d.norm() > 0.0) trunk += d.normalized();
  }
  require(trunk.norm() > 0.0, "loop_motion: the skeleton has no trunk");
  Eigen::Index axis = 0;
  trunk.cwiseAbs().maxCoeff(&axis);
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[axis] = trunk[axis] > 0.0 ? 1.0 : -1.0;
  return up;
}

// The rotation about `up` nearest to r (its heading part).
Eigen::Matrix3d heading_part(const Eigen::Matrix3d& r, const Eigen::Vector3d& up) {
  const Eigen::Vector3d h = up.unitOrthogonal();
  Eigen::Vector3d t = r * h;
  t -= t.dot(up) * up;
  const double yaw = std::atan2(h.cross(t).dot(up), h.dot(t));
  return Eigen::AngleAxisd(yaw, up).toRotationMatrix();
}

// How different two frames' poses are: every segment relative to the pelvis, and the pelvis's tilt.
double pose_cost(const SkeletonMotion& w, std::size_t a, std::size_t b, const Eigen::Vector3d& up) {
  const SegmentArray<Eigen::Matrix3d>& ra = w.rotations[a];
  const SegmentArray<Eigen::Matrix3d>& rb = w.rotations[b];
  const std::size_t pelvis = index(ImuSegment::kPelvis);
  double cost = 0.0;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    if (s == pelvis) continue;
    cost += angle_deg(ra[pelvis].transpose() * ra[s], rb[pelvis].transpose() * rb[s]);
  }
  const Eigen::Matrix3d tilt_a = heading_part(ra[pelvis], up).transpose() * ra[pelvis];
  const Eigen::Matrix3d tilt_b = heading_part(rb[pelvis], up).transpose() * rb[pelvis];
  return cost + angle_deg(tilt_a, tilt_b);
}

SkeletonPose transformed(const SkeletonPose& p, const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  SkeletonPose o = p;
  for (Eigen::Vector3d* v :
       {&o.pelvis_top, &o.left_hip, &o.right_hip, &o.thorax_base, &o.thorax_top, &o.arm_shoulder,
        &o.arm_elbow, &o.arm_wrist, &o.leg_hip, &o.leg_knee, &o.leg_ankle}) {
    *v = r * *v + t;
  }
  o.pelvis_rotation = r * p.pelvis_rotation;
  o.thorax_rotation = r * p.thorax_rotation;
  o.thigh_rotation = r * p.thigh_rotation;
  return o;
}

}  // namespace

LoopedMotion loop_motion(const SkeletonMotion& walk, double duration_s, double min_loop_s) {
  require(std::isfinite(duration_s) && duration_s > 0.0,
          "loop_motion: the duration must be > 0 s, got " + std::to_string(duration_s));
  require(walk.rate_hz > 0.0 && walk.poses.size() == walk.rotations.size(),
          "loop_motion: the walk needs a rate and one rotation set per pose");
  const std::size_t n = walk.poses.size();
  const auto min_frames = static_cast<std::size_t>(std::ceil(min_loop_s * walk.rate_hz));
  require(n >= 2 * min_frames + 2, "loop_motion: the walk (" + std::to_string(n) +
                                       " frames) is shorter than " + "twice the shortest loop (" +
                                       std::to_string(min_loop_s) + " s)");
  const Eigen::Vector3d up = up_axis(walk);
  LoopedMotion out;
  // The seam: the pair whose poses and pose changes (the next frames) agree best.
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < n / 3; ++i) {
    for (std::size_t j = i + min_frames; j + 1 < n; ++j) {
      const double c =
          pose_cost(walk, i, j, up) + pose_cost(walk, i + 1, j + 1, up) + pose_cost(walk, i - 1, j - 1, up);
      if (c < best) {
        best = c;
        out.seam_begin = i;
        out.seam_end = j;
      }
    }
  }
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    const std::size_t pelvis = index(ImuSegment::kPelvis);
    const double d =
        s == pelvis
            ? angle_deg(heading_part(walk.rotations[out.seam_begin][pelvis], up).transpose() *
                            walk.rotations[out.seam_begin][pelvis],
                        heading_part(walk.rotations[out.seam_end][pelvis], up).transpose() *
                            walk.rotations[out.seam_end][pelvis])
            : angle_deg(
                  walk.rotations[out.seam_begin][pelvis].transpose() * walk.rotations[out.seam_begin][s],
                  walk.rotations[out.seam_end][pelvis].transpose() * walk.rotations[out.seam_end][s]);
    out.seam_mismatch_deg = std::max(out.seam_mismatch_deg, d);
  }
  // One seam step: frame seam_begin carried onto frame seam_end (heading and root position).
  const std::size_t pelvis = index(ImuSegment::kPelvis);
  const Eigen::Matrix3d step_r = heading_part(
      walk.rotations[out.seam_end][pelvis] * walk.rotations[out.seam_begin][pelvis].transpose(), up);
  const Eigen::Vector3d step_t =
      walk.poses[out.seam_end].pelvis_top - step_r * walk.poses[out.seam_begin].pelvis_top;

  out.motion.rate_hz = walk.rate_hz;
  const auto wanted = static_cast<std::size_t>(std::ceil(duration_s * walk.rate_hz)) + 1;
  for (std::size_t k = 0; k < out.seam_end; ++k) {
    out.motion.poses.push_back(walk.poses[k]);
    out.motion.rotations.push_back(walk.rotations[k]);
  }
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  out.copies = 0;
  while (out.motion.poses.size() < wanted) {
    // Compose: the next copy = the current transform after one more seam step.
    t = r * step_t + t;
    r = r * step_r;
    ++out.copies;
    for (std::size_t k = out.seam_begin; k < out.seam_end && out.motion.poses.size() < wanted; ++k) {
      out.motion.poses.push_back(transformed(walk.poses[k], r, t));
      SegmentArray<Eigen::Matrix3d> rot = walk.rotations[k];
      for (Eigen::Matrix3d& m : rot) m = r * m;
      out.motion.rotations.push_back(rot);
    }
  }
  return out;
}

}  // namespace rehab::imu
