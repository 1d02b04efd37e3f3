#include "rehab/imu/kinematics/heading_drift.hpp"

#include <cmath>
#include <optional>

#include "rehab/core/error.hpp"

namespace rehab::imu {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The segment whose heading each one is kept relative to; the pelvis is the root.
std::optional<ImuSegment> parent_of(ImuSegment s) {
  switch (s) {
    case ImuSegment::kThorax:
    case ImuSegment::kThigh:
      return ImuSegment::kPelvis;
    case ImuSegment::kUpperArm:
      return ImuSegment::kThorax;
    case ImuSegment::kForearm:
      return ImuSegment::kUpperArm;
    case ImuSegment::kShank:
      return ImuSegment::kThigh;
    case ImuSegment::kPelvis:
      return std::nullopt;
  }
  return std::nullopt;
}

double wrap(double a) { return std::remainder(a, 2.0 * kPi); }

}  // namespace

void check_heading_drift_options(const HeadingDriftOptions& o) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  require(positive(o.reference_s), "heading drift: reference_s must be > 0");
  require(std::isfinite(o.reference_start_s) && o.reference_start_s >= 0.0,
          "heading drift: reference_start_s must be >= 0");
  require(positive(o.average_s), "heading drift: average_s must be > 0");
  require(positive(o.correction_s), "heading drift: correction_s must be > 0");
  require(positive(o.speed_average_s), "heading drift: speed_average_s must be > 0");
  require(std::isfinite(o.min_horizontal) && o.min_horizontal > 0.0 && o.min_horizontal < 1.0,
          "heading drift: min_horizontal must be in (0, 1)");
  require(std::isfinite(o.min_speed_rad_s) && o.min_speed_rad_s >= 0.0,
          "heading drift: min_speed_rad_s must be >= 0");
}

HeadingDriftCorrector::HeadingDriftCorrector(HeadingDriftOptions options, double rate_hz)
    : options_(options) {
  check_heading_drift_options(options_);
  require(std::isfinite(rate_hz) && rate_hz > 0.0, "heading drift: the sensors' rate must be > 0");
  dt_ = 1.0 / rate_hz;
  average_weight_ = std::min(1.0, dt_ / options_.average_s);
  correction_gain_ = std::min(1.0, dt_ / options_.correction_s);
  speed_weight_ = std::min(1.0, dt_ / options_.speed_average_s);
  reference_begin_ = static_cast<std::size_t>(std::ceil(options_.reference_start_s * rate_hz));
  reference_end_ = reference_begin_ + static_cast<std::size_t>(std::ceil(options_.reference_s * rate_hz));
  for (auto& m : mean_) m.setZero();
  for (auto& r : reference_) r.setZero();
}

void HeadingDriftCorrector::correct(SegmentArray<Eigen::Quaterniond>& aligned,
                                    const SegmentArray<SensorAxes>& axes) {
  if (!options_.enabled) return;
  SegmentArray<std::optional<double>> yaw;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    if (have_previous_) {
      const double turned = previous_[s].angularDistance(aligned[s]);
      if (std::isfinite(turned))
        speed_rad_s_[s] = (1.0 - speed_weight_) * speed_rad_s_[s] + speed_weight_ * turned / dt_;
    }
    previous_[s] = aligned[s];
    aligned[s] =
        Eigen::Quaterniond(Eigen::AngleAxisd(correction_rad_[s], Eigen::Vector3d::UnitZ())) * aligned[s];
    const Eigen::Vector3d l = aligned[s] * axes[s].lateral;
    if (l.allFinite() && std::hypot(l.x(), l.y()) >= options_.min_horizontal)
      yaw[s] = std::atan2(l.y(), l.x());
  }
  const bool before_reference = samples_ < reference_begin_;
  const bool reference_stretch = samples_ < reference_end_;
  for (const ImuSegment child : kImuSegments) {
    const auto parent = parent_of(child);
    const std::size_t c = index(child);
    if (!parent || !yaw[c] || !yaw[index(*parent)] || speed_rad_s_[c] < options_.min_speed_rad_s) continue;
    const double r = *yaw[c] - *yaw[index(*parent)];
    const Eigen::Vector2d u(std::cos(r), std::sin(r));
    mean_[c] = (1.0 - average_weight_) * mean_[c] + average_weight_ * u;
    if (before_reference) continue;
    if (reference_stretch) {
      reference_[c] += u;
      continue;
    }
    if (reference_[c].squaredNorm() == 0.0) continue;  // never measured in the reference stretch
    const double off =
        wrap(std::atan2(mean_[c].y(), mean_[c].x()) - std::atan2(reference_[c].y(), reference_[c].x()));
    correction_rad_[c] = wrap(correction_rad_[c] - correction_gain_ * off);
  }
  have_previous_ = true;
  ++samples_;
}

double HeadingDriftCorrector::correction_deg(ImuSegment s) const {
  return correction_rad_[index(s)] * 180.0 / kPi;
}

double HeadingDriftCorrector::relative_heading_deg(ImuSegment s) const {
  const Eigen::Vector2d& m = mean_[index(s)];
  return std::atan2(m.y(), m.x()) * 180.0 / kPi;
}

}  // namespace rehab::imu
