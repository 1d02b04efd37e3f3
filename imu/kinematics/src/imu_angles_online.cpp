// One sample at a time: the N-pose found as find_static_pose_end finds it, the orientations as
// sensor_orientations computes them, the angles by joint_flexion_deg's definitions (imu_angles_online.hpp).
#include "rehab/imu/kinematics/imu_angles_online.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "rehab/core/error.hpp"
#include "rehab/core/kinematics.hpp"

namespace rehab::imu {
namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

}  // namespace

OrientationTracker::OrientationTracker(const SegmentArray<Eigen::Vector3d>& initial_bias, double rate_hz,
                                       const OrientationSourceFactory& filters, const RestPhaseOptions& rest)
    : dt_(1.0 / rate_hz),
      rest_(rest),
      window_(std::max<std::size_t>(2, static_cast<std::size_t>(rest.window_s * rate_hz))),
      bias_(initial_bias) {
  require(rate_hz > 0.0, "imu angles: the stream's rate must be > 0");
  for (auto& f : source_) f = filters();
}

SegmentArray<Eigen::Quaterniond> OrientationTracker::update(const SegmentArray<ImuSample>& x) {
  if (rest_.enabled) {
    SegmentArray<Eigen::Vector3d> gyr;
    for (std::size_t s = 0; s < kImuSegmentCount; ++s) gyr[s] = x[s].gyr_rad_s;
    recent_.push_back(gyr);
    if (recent_.size() > window_) recent_.pop_front();
  }
  if (rest_.enabled && recent_.size() == window_) {
    // Whole body still over the window ending here: every sensor's spread about its mean is small.
    bool still = true;
    SegmentArray<Eigen::Vector3d> mean;
    for (std::size_t s = 0; s < kImuSegmentCount && still; ++s) {
      mean[s].setZero();
      for (const auto& r : recent_) mean[s] += r[s];
      mean[s] /= static_cast<double>(window_);
      for (std::size_t j = 0; j < window_ && still; ++j) {
        const Eigen::Vector3d d = recent_[j][s] - mean[s];
        still = d.allFinite() && d.norm() <= rest_.threshold_rad_s;
      }
    }
    // The bias is the mean of the window's first half: a movement starting inside the window starts
    // slowly (its rate still under the threshold) and must not be taken for bias.
    if (still) {
      for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
        Eigen::Vector3d early = Eigen::Vector3d::Zero();
        for (std::size_t j = 0; j < window_ - window_ / 2; ++j) early += recent_[j][s];
        bias_[s] = early / static_cast<double>(window_ - window_ / 2);
      }
    }
  }
  SegmentArray<Eigen::Quaterniond> q;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    fused_[s] = !x[s].orientation.has_value();
    q[s] = x[s].orientation ? x[s].orientation->normalized()
                            : source_[s]->update(x[s].gyr_rad_s - bias_[s], x[s].acc_m_s2, dt_);
  }
  return q;
}

std::array<double, 4> imu_joint_angles_at(const SegmentArray<Eigen::Quaterniond>& aligned,
                                          const SegmentArray<SensorAxes>& axes) {
  const SkeletonPose p = pose_from_segments(aligned, axes);
  // joint_flexion_deg's definitions, one pose: the pelvis from its hips and the root above them, the thorax
  // and the thigh with the calibrated lateral axes in place of the trial means.
  const SegmentAxes pelvis =
      segment_axes(p.pelvis_top - 0.5 * (p.left_hip + p.right_hip), p.left_hip - p.right_hip);
  const Eigen::Vector3d thigh = p.leg_knee - p.leg_hip;
  const Eigen::Vector3d shank = p.leg_ankle - p.leg_knee;
  const Eigen::Vector3d upper_arm = p.arm_elbow - p.arm_shoulder;
  const Eigen::Vector3d forearm = p.arm_wrist - p.arm_elbow;
  const SegmentAxes thigh_axes =
      segment_axes(-thigh, p.thigh_rotation * axes[index(ImuSegment::kThigh)].lateral);
  const SegmentAxes thorax_axes = segment_axes(p.thorax_top - p.thorax_base,
                                               p.thorax_rotation * axes[index(ImuSegment::kThorax)].lateral);
  return {flexion_in_deg(thorax_axes, upper_arm), included_angle_deg(upper_arm, forearm),
          flexion_in_deg(pelvis, thigh), -flexion_in_deg(thigh_axes, shank)};
}

OnlineImuAngles::OnlineImuAngles(const SegmentArray<SensorAxes>& calibrated, double rate_hz,
                                 OrientationSourceFactory filters, OnlineAnglesOptions options)
    : calibrated_(calibrated),
      axes_(calibrated),
      rate_hz_(rate_hz),
      filters_(std::move(filters)),
      options_(options) {
  require(std::isfinite(rate_hz) && rate_hz > 0.0, "imu angles: the sensors' rate must be > 0");
  min_samples_ = static_cast<std::size_t>(std::ceil(options_.limits.min_static_s * rate_hz));
  ref_n_ = std::max<std::size_t>(1, static_cast<std::size_t>(0.25 * rate_hz));
  require(std::isfinite(options_.max_npose_s) && options_.max_npose_s >= options_.limits.min_static_s,
          "imu angles: max_npose_s must be at least min_static_s");
  check_heading_drift_options(options_.heading);
  max_held_ = std::max(min_samples_, static_cast<std::size_t>(options_.max_npose_s * rate_hz));
}

bool OnlineImuAngles::still(const SegmentArray<ImuSample>& x) const {
  bool still = true;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    const Eigen::Vector3d d = x[s].gyr_rad_s - (*reference_)[s];
    still = still && d.allFinite() && d.norm() <= options_.limits.static_gyro_threshold_rad_s;
  }
  return still;
}

void OnlineImuAngles::take_reference(std::size_t n) {
  // A reference rate per sensor (its bias) from the first quarter second, as find_static_pose_end.
  SegmentArray<Eigen::Vector3d> ref;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    ref[s].setZero();
    for (std::size_t k = 0; k < n; ++k) ref[s] += held_[k][s].gyr_rad_s;
    ref[s] /= static_cast<double>(n);
  }
  reference_ = ref;
}

bool OnlineImuAngles::end_npose(std::size_t end, std::vector<Angles>& out) {
  if (end < min_samples_) {
    ++refusals_;
    last_refusal_ = "imu calibration: the recording must start with the static N-pose of at least " +
                    fmt(options_.limits.min_static_s) + " s; it holds still for " +
                    fmt(static_cast<double>(end) / rate_hz_) + " s";
    return false;
  }
  // Leave out the last 0.1 s: the movement is already starting there.
  const std::size_t static_end =
      end - std::min(end - min_samples_ / 2, static_cast<std::size_t>(0.1 * rate_hz_));
  SegmentArray<Eigen::Vector3d> bias;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < static_end; ++k) b += held_[k][s].gyr_rad_s;
    bias[s] = b / static_cast<double>(static_end);
    axes_[s] = calibrated_[s];
    axes_[s].gyro_bias_rad_s = bias[s];
  }
  tracker_.emplace(bias, rate_hz_, filters_, options_.rest);
  std::vector<SegmentArray<Eigen::Quaterniond>> q;
  q.reserve(held_.size());
  for (const auto& x : held_) q.push_back(tracker_->update(x));
  heading_ = heading_alignment(q[static_end - 1], axes_);
  static_end_ = held_from_ + static_end;
  alignment_ = static_end_ - 1;
  for (std::size_t k = 0; k < held_.size(); ++k) {
    SegmentArray<Eigen::Quaterniond> aligned;
    for (std::size_t s = 0; s < kImuSegmentCount; ++s) aligned[s] = heading_[s] * q[k][s];
    out.push_back({held_from_ + k, imu_joint_angles_at(aligned, axes_)});
  }
  held_.clear();
  held_.shrink_to_fit();
  drift_.emplace(options_.heading, rate_hz_);
  phase_ = Phase::kTracking;
  return true;
}

void OnlineImuAngles::push(const SegmentArray<ImuSample>& x, std::vector<Angles>& out) {
  const std::size_t k = pushed_++;
  if (phase_ == Phase::kTracking) {
    const SegmentArray<Eigen::Quaterniond> q = tracker_->update(x);
    SegmentArray<Eigen::Quaterniond> aligned;
    for (std::size_t s = 0; s < kImuSegmentCount; ++s) aligned[s] = heading_[s] * q[s];
    drift_->correct(aligned, axes_);
    out.push_back({k, imu_joint_angles_at(aligned, axes_)});
    return;
  }
  held_.push_back(x);
  if (!reference_) {
    if (held_.size() < ref_n_) return;
    take_reference(ref_n_);
  }
  while (scanned_ < held_.size()) {
    if (still(held_[scanned_])) {
      ++scanned_;
      continue;
    }
    if (end_npose(scanned_, out)) return;
    // Refused (too short): the search starts again with the next sample.
    held_.clear();
    reference_.reset();
    scanned_ = 0;
    held_from_ = pushed_;
    return;
  }
  // Still all along for max_npose_s: ended here, as a recording that ends still is at finish().
  if (held_.size() >= max_held_) (void)end_npose(held_.size(), out);
}

void OnlineImuAngles::finish(std::vector<Angles>& out) {
  if (phase_ != Phase::kNPose || held_.empty()) return;
  if (!reference_) take_reference(std::max<std::size_t>(1, std::min(held_.size(), ref_n_)));
  while (scanned_ < held_.size() && still(held_[scanned_])) ++scanned_;
  if (!end_npose(scanned_, out)) {
    held_.clear();
    reference_.reset();
    scanned_ = 0;
    held_from_ = pushed_;
  }
}

}  // namespace rehab::imu
