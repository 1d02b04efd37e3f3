// Sensor-to-segment calibration: N-pose (gravity -> P, gyro bias), then the flexion axis of each limb
// segment from its functional movement (principal axis of its angular rate, signed by the movement's
// known direction: flexion turns a segment about -L, docs/ANGLES.md).
#include "rehab/imu/kinematics/sensor_calibration.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/core/kinematics.hpp"
#include "rehab/imu/kinematics/imu_angles.hpp"

namespace rehab::imu {

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

std::string sensor_label(ImuSegment s) {
  return "imu calibration: sensor '" + std::string(segment_name(s)) + "'";
}

Eigen::Vector3d corrected_gyro(const ImuStream& stream, std::size_t k, ImuSegment s,
                               const SegmentArray<SensorAxes>& axes) {
  return stream.samples[k][index(s)].gyr_rad_s - axes[index(s)].gyro_bias_rad_s;
}

struct Axis {
  Eigen::Vector3d direction;
  double planarity;
  std::size_t samples;
};

// Principal axis of the angular rates at `picked`, signed so that the movement's first strong sample turns
// about +direction when `first_positive`, else the fastest sample does.
Axis principal_axis(const std::vector<Eigen::Vector3d>& rates) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& w : rates) scatter += w * w.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d values = eig.eigenvalues();  // ascending
  Axis a;
  a.direction = eig.eigenvectors().col(2);
  a.planarity = values[2] > 0.0 ? std::sqrt(std::max(0.0, values[1]) / values[2]) : 1.0;
  a.samples = rates.size();
  return a;
}

// L from a movement axis: orthogonal to P, signed so that `flexion_rate` (a rate of the segment while it
// flexes) turns about -L.
void set_lateral(ImuSegment s, const Axis& axis, const Eigen::Vector3d& flexion_rate,
                 const CalibrationLimits& limits, SensorAxes* out) {
  require(axis.samples >= limits.min_movement_samples,
          sensor_label(s) + ": its functional movement was not found (" + std::to_string(axis.samples) +
              " moving samples, need " + std::to_string(limits.min_movement_samples) + ")");
  require(axis.planarity <= limits.max_axis_planarity,
          sensor_label(s) + ": the movement was not about one axis (planarity " + fmt(axis.planarity) +
              ", limit " + fmt(limits.max_axis_planarity) + "): redo it as a plain flexion");
  Eigen::Vector3d l = axis.direction;
  if (l.dot(flexion_rate) > 0.0) l = -l;  // a zero rate keeps the eigenvector's sign (resolved later)
  const double off = std::abs(90.0 - std::acos(std::clamp(l.dot(out->proximal), -1.0, 1.0)) * kRadToDeg);
  require(off <= limits.max_axis_off_orthogonal_deg,
          sensor_label(s) + ": the movement's axis is " + fmt(off) +
              " deg off orthogonal to the segment (limit " + fmt(limits.max_axis_off_orthogonal_deg) +
              "): the sensor moved on the segment or the pose was wrong");
  out->lateral = (l - l.dot(out->proximal) * out->proximal).normalized();
  out->axis_planarity = axis.planarity;
  out->axis_off_orthogonal_deg = off;
  out->movement_samples = axis.samples;
}

// The thigh's and shank's L signs: the axes are the principal ones of each segment's rate, whose sign is
// not seen in the rates alone, so it comes from the one-sidedness of the knee over
// [cal.walk_start, cal.walk_end): it flexes, it does not hyperextend by tens of degrees.
SegmentArray<SensorAxes> leg_signs_from_the_knee(const ImuStream& stream, const SensorCalibration& cal,
                                                 const OrientationSourceFactory& filters) {
  const auto orientation = sensor_orientations(stream, cal.sensor, filters);
  // With a wrong sign a segment's forward tilt reads as backward once the headings are aligned, and the
  // knee, measured in the thigh's own calibrated frame, reads tens of degrees of hyperextension in part of
  // the cycle. Of the four sign pairs keep the one whose knee hyperextends least (its 5th percentile is
  // highest). (The angles of joint_flexion_deg cannot tell: they take the knee's hinge from the bend.)
  auto low_knee = [&](const SegmentArray<SensorAxes>& axes) {
    const SegmentArray<Eigen::Quaterniond> c = heading_alignment(orientation[cal.static_end - 1], axes);
    const std::size_t t = index(ImuSegment::kThigh);
    const std::size_t sh = index(ImuSegment::kShank);
    std::vector<double> knee;
    for (std::size_t k = cal.walk_start; k < cal.walk_end; ++k) {
      const Eigen::Quaterniond qt = c[t] * orientation[k][t];
      const Eigen::Quaterniond qs = c[sh] * orientation[k][sh];
      const SegmentAxes thigh = segment_axes(qt * axes[t].proximal, qt * axes[t].lateral);
      const double v = -flexion_in_deg(thigh, -(qs * axes[sh].proximal));
      if (std::isfinite(v)) knee.push_back(v);
    }
    if (knee.empty()) return -1e9;
    const auto at = knee.begin() + static_cast<std::ptrdiff_t>(knee.size() / 20);
    std::nth_element(knee.begin(), at, knee.end());
    return *at;
  };
  SegmentArray<SensorAxes> best = cal.sensor;
  double best_low = -1e9;
  for (double thigh_sign : {1.0, -1.0}) {
    for (double shank_sign : {1.0, -1.0}) {
      SegmentArray<SensorAxes> c = cal.sensor;
      c[index(ImuSegment::kThigh)].lateral *= thigh_sign;
      c[index(ImuSegment::kShank)].lateral *= shank_sign;
      const double low = low_knee(c);
      if (low > best_low) {
        best_low = low;
        best = c;
      }
    }
  }
  return best;
}

}  // namespace

Eigen::Quaterniond SensorAxes::sensor_to_segment() const {
  Eigen::Matrix3d f;  // columns: the segment's A, L, P in sensor coordinates
  f << lateral.cross(proximal), lateral, proximal;
  return Eigen::Quaterniond(f.transpose()).normalized();
}

std::size_t find_static_pose_end(const ImuStream& stream, const CalibrationLimits& limits) {
  require(stream.rate_hz > 0.0, "imu calibration: the stream's rate must be > 0");
  const std::size_t min_samples = static_cast<std::size_t>(std::ceil(limits.min_static_s * stream.rate_hz));
  // A reference rate per sensor (its bias) from the first quarter second; the pose ends where any sensor
  // departs from it by more than the threshold.
  const std::size_t ref_n = std::max<std::size_t>(
      1, std::min(stream.samples.size(), static_cast<std::size_t>(0.25 * stream.rate_hz)));
  SegmentArray<Eigen::Vector3d> ref;
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    ref[s].setZero();
    for (std::size_t k = 0; k < ref_n; ++k) ref[s] += stream.samples[k][s].gyr_rad_s;
    ref[s] /= static_cast<double>(ref_n);
  }
  std::size_t end = 0;
  while (end < stream.samples.size()) {
    bool still = true;
    for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
      const Eigen::Vector3d d = stream.samples[end][s].gyr_rad_s - ref[s];
      still = still && d.allFinite() && d.norm() <= limits.static_gyro_threshold_rad_s;
    }
    if (!still) break;
    ++end;
  }
  require(end >= min_samples,
          "imu calibration: the recording must start with the static N-pose of at least " +
              fmt(limits.min_static_s) + " s; it holds still for " +
              fmt(static_cast<double>(end) / stream.rate_hz) + " s");
  // Leave out the last 0.1 s: the movement is already starting there.
  return end - std::min(end - min_samples / 2, static_cast<std::size_t>(0.1 * stream.rate_hz));
}

std::size_t find_walk_start(const ImuStream& stream, const SegmentArray<SensorAxes>& axes, std::size_t from,
                            const CalibrationLimits& limits) {
  for (std::size_t k = from; k < stream.samples.size(); ++k) {
    if (corrected_gyro(stream, k, ImuSegment::kThigh, axes).norm() > limits.moving_rad_s) return k;
  }
  return stream.samples.size();
}

namespace {

// The still stretch at the start (the N-pose, or standing before a walk): each sensor's gyro bias and
// gravity -> P, with their residuals checked; L is any axis orthogonal to P until the movement gives it.
// `still_where` names the stretch in the refusal ("in the N-pose", "while standing").
SensorCalibration calibrate_still_stretch(const ImuStream& stream, const CalibrationLimits& limits,
                                          const std::string& still_where) {
  SensorCalibration cal;
  cal.rate_hz = stream.rate_hz;
  cal.static_end = find_static_pose_end(stream, limits);
  for (ImuSegment seg : kImuSegments) {
    const std::size_t s = index(seg);
    Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < cal.static_end; ++k) {
      gyro += stream.samples[k][s].gyr_rad_s;
      acc += stream.samples[k][s].acc_m_s2;
    }
    const auto n = static_cast<double>(cal.static_end);
    gyro /= n;
    acc /= n;
    double spread = 0.0;
    for (std::size_t k = 0; k < cal.static_end; ++k)
      spread += (stream.samples[k][s].gyr_rad_s - gyro).squaredNorm();
    SensorAxes& a = cal.sensor[s];
    a.gyro_bias_rad_s = gyro;
    a.static_gyro_rms_dps = std::sqrt(spread / n) * kRadToDeg;
    a.gravity_error_m_s2 = std::abs(acc.norm() - kGravity);
    require(a.static_gyro_rms_dps <= limits.max_static_gyro_rms_dps,
            sensor_label(seg) + ": not still " + still_where + " (gyro spread " + fmt(a.static_gyro_rms_dps) +
                " deg/s, limit " + fmt(limits.max_static_gyro_rms_dps) + ")");
    require(a.gravity_error_m_s2 <= limits.max_gravity_error_m_s2,
            sensor_label(seg) + ": its accelerometer reads " + fmt(acc.norm()) + " m/s^2 at rest (g is " +
                fmt(kGravity) + "): a faulty or uncalibrated sensor, or a wrong unit");
    a.proximal = acc.normalized();
    a.lateral = a.proximal.unitOrthogonal();
  }
  return cal;
}

}  // namespace

SensorCalibration calibrate_sensors(const ImuStream& stream, const CalibrationLimits& limits,
                                    const OrientationSourceFactory& filters) {
  // N-pose: bias, gravity -> P, their residuals.
  SensorCalibration cal = calibrate_still_stretch(stream, limits, "in the N-pose");

  // Walking starts where the thigh first turns fast after the N-pose.
  const std::size_t count = stream.samples.size();
  cal.walk_start = find_walk_start(stream, cal.sensor, cal.static_end, limits);
  const auto walk_samples = static_cast<double>(count - cal.walk_start);
  require(walk_samples >= limits.min_walk_s * stream.rate_hz,
          "imu calibration: the recording must end with at least " + fmt(limits.min_walk_s) +
              " s of walking after the arm movements (found " + fmt(walk_samples / stream.rate_hz) + " s)");

  // Forearm: elbow flexions, the upper arm still. Upper arm: arm swings. Both before walking.
  std::vector<Eigen::Vector3d> fore, upper;
  Eigen::Vector3d fore_first = Eigen::Vector3d::Zero(), upper_first = Eigen::Vector3d::Zero();
  for (std::size_t k = cal.static_end; k < cal.walk_start; ++k) {
    const Eigen::Vector3d wu = corrected_gyro(stream, k, ImuSegment::kUpperArm, cal.sensor);
    const Eigen::Vector3d wf = corrected_gyro(stream, k, ImuSegment::kForearm, cal.sensor);
    if (wu.norm() < limits.still_rad_s && wf.norm() > limits.moving_rad_s) {
      if (fore.size() < 20) fore_first += wf;  // the first flexion: the elbow bends first
      fore.push_back(wf);
    }
    if (wu.norm() > limits.moving_rad_s) {
      if (upper.size() < 20) upper_first += wu;  // the first swing goes forward
      upper.push_back(wu);
    }
  }
  // Thorax and pelvis: the bow, after the arm swings (the trunk turning, the thigh still).
  for (ImuSegment seg : {ImuSegment::kThorax, ImuSegment::kPelvis}) {
    std::vector<Eigen::Vector3d> rates;
    Eigen::Vector3d first = Eigen::Vector3d::Zero();
    for (std::size_t k = cal.static_end; k < cal.walk_start; ++k) {
      const Eigen::Vector3d w = corrected_gyro(stream, k, seg, cal.sensor);
      if (w.norm() > 0.5 * limits.moving_rad_s) {
        if (rates.size() < 20) first += w;  // the bow goes forward first
        rates.push_back(w);
      }
    }
    set_lateral(seg, principal_axis(rates), first, limits, &cal.sensor[index(seg)]);
  }
  set_lateral(ImuSegment::kForearm, principal_axis(fore), fore_first, limits,
              &cal.sensor[index(ImuSegment::kForearm)]);
  set_lateral(ImuSegment::kUpperArm, principal_axis(upper), upper_first, limits,
              &cal.sensor[index(ImuSegment::kUpperArm)]);

  // Thigh and shank: walking. The axis is the principal one of each segment's rate; its sign is not seen
  // in the rates alone, so it comes from the one-sidedness of the knee: it flexes, it does not
  // hyperextend by tens of degrees.
  for (ImuSegment seg : {ImuSegment::kThigh, ImuSegment::kShank}) {
    std::vector<Eigen::Vector3d> rates;
    for (std::size_t k = cal.walk_start; k < count; ++k) {
      const Eigen::Vector3d w = corrected_gyro(stream, k, seg, cal.sensor);
      if (w.norm() > 0.5 * limits.moving_rad_s) rates.push_back(w);
    }
    set_lateral(seg, principal_axis(rates), Eigen::Vector3d::Zero(), limits, &cal.sensor[index(seg)]);
  }
  cal.walk_end = count;
  cal.sensor = leg_signs_from_the_knee(stream, cal, filters);
  return cal;
}

std::pair<std::size_t, std::size_t> find_longest_walk(const ImuStream& stream,
                                                      const SegmentArray<SensorAxes>& axes, std::size_t from,
                                                      const CalibrationLimits& limits,
                                                      const WalkCalibrationLimits& walk) {
  const std::size_t n = stream.samples.size();
  const auto max_gap = static_cast<std::size_t>(walk.max_stride_gap_s * stream.rate_hz);
  std::pair<std::size_t, std::size_t> best{n, n};
  std::size_t first = n, last = n;  // the current stretch: first and last fast sample
  auto close = [&] {
    if (first < n && (best.first == n || last + 1 - first > best.second - best.first))
      best = {first, last + 1};
  };
  for (std::size_t k = from; k < n; ++k) {
    if (corrected_gyro(stream, k, ImuSegment::kThigh, axes).norm() <= limits.moving_rad_s) continue;
    if (first < n && k - last > max_gap) {
      close();
      first = n;
    }
    if (first == n) first = k;
    last = k;
  }
  close();
  return best;
}

SensorCalibration calibrate_sensors_from_walk(const ImuStream& stream, const CalibrationLimits& limits,
                                              const WalkCalibrationLimits& walk,
                                              const OrientationSourceFactory& filters) {
  // The standing stretch: bias, gravity -> P, as in the N-pose.
  SensorCalibration cal = calibrate_still_stretch(stream, limits, "while standing");
  const std::pair<std::size_t, std::size_t> walk_span =
      find_longest_walk(stream, cal.sensor, cal.static_end, limits, walk);
  const std::size_t walk_start = walk_span.first;
  const std::size_t walk_end = walk_span.second;
  const std::size_t walked = walk_end - walk_start;
  require(walk_start < walk_end && static_cast<double>(walked) >= walk.min_walk_s * stream.rate_hz,
          "imu calibration: no stretch of walking of at least " + fmt(walk.min_walk_s) +
              " s after the standing (the longest: " + fmt(static_cast<double>(walked) / stream.rate_hz) +
              " s; walking = the thigh turning faster than " + fmt(limits.moving_rad_s) +
              " rad/s at least every " + fmt(walk.max_stride_gap_s) + " s)");
  cal.walk_start = walk_start;
  cal.walk_end = walk_end;

  // Limb segments: the principal axis of each one's rate over the walk (the fast samples).
  // Real sensors on soft tissue wobble at every heel strike: on the qmt example the thigh's rate about its
  // long axis jumps by +/-10 rad/s for a few samples each step, more than the swing's +/-5 rad/s at about
  // 1 Hz, and its raw principal axis came out 76 deg off orthogonal to P. A centred moving average of
  // walk.swing_window_s keeps the swing and removes the wobble. The arm also turns about its long axis, so
  // its rate is taken orthogonal to P: the swing.
  const auto half = static_cast<std::size_t>(0.5 * walk.swing_window_s * stream.rate_hz);
  for (ImuSegment seg :
       {ImuSegment::kUpperArm, ImuSegment::kForearm, ImuSegment::kThigh, ImuSegment::kShank}) {
    const bool arm = seg == ImuSegment::kUpperArm || seg == ImuSegment::kForearm;
    const Eigen::Vector3d& p = cal.sensor[index(seg)].proximal;
    std::vector<Eigen::Vector3d> rates;
    for (std::size_t k = walk_start + half; k + half < walk_end; ++k) {
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      for (std::size_t j = k - half; j <= k + half; ++j) w += corrected_gyro(stream, j, seg, cal.sensor);
      w /= static_cast<double>(2 * half + 1);
      if (arm) w -= w.dot(p) * p;
      if (w.norm() > 0.5 * limits.moving_rad_s) rates.push_back(w);
    }
    set_lateral(seg, principal_axis(rates), Eigen::Vector3d::Zero(), limits, &cal.sensor[index(seg)]);
  }
  cal.sensor = leg_signs_from_the_knee(stream, cal, filters);

  // Thorax and pelvis barely flex in walking, so their rates do not give L; their linear acceleration does:
  // the body speeds up and slows down at every step, more along its forward axis A than sideways. A is the
  // principal axis of the free acceleration orthogonal to P over the walk; L = P x A.
  const auto q = sensor_orientations(stream, cal.sensor, filters);
  auto free_acc = [&](std::size_t k, ImuSegment seg) -> Eigen::Vector3d {
    const Eigen::Vector3d f = stream.samples[k][index(seg)].acc_m_s2 -
                              q[k][index(seg)].conjugate() * Eigen::Vector3d(0, 0, kGravity);
    const Eigen::Vector3d& p = cal.sensor[index(seg)].proximal;
    return f - f.dot(p) * p;
  };
  for (ImuSegment seg : {ImuSegment::kThorax, ImuSegment::kPelvis}) {
    std::vector<Eigen::Vector3d> acc;
    for (std::size_t k = walk_start; k < walk_end; ++k) acc.push_back(free_acc(k, seg));
    const Axis forward = principal_axis(acc);
    SensorAxes& a = cal.sensor[index(seg)];
    require(forward.planarity <= walk.max_trunk_acc_planarity,
            sensor_label(seg) + ": its acceleration in walking has no main horizontal direction (ratio " +
                fmt(forward.planarity) + ", limit " + fmt(walk.max_trunk_acc_planarity) +
                "): the forward axis cannot be found");
    a.lateral = a.proximal.cross(forward.direction).normalized();
    a.axis_planarity = forward.planarity;
    a.axis_off_orthogonal_deg = 0.0;  // orthogonal to P by construction
    a.movement_samples = forward.samples;
  }
  // Signs. The pelvis: the hip flexes more than it extends in walking (ANGLES.md: about -10..+30 deg), so
  // the sign whose mean hip angle is higher. The thorax: its forward acceleration goes with the pelvis's.
  // The forearm: with the elbow bent it points forward in the thorax's frame. The upper arm: the elbow
  // flexes (the forearm forward of the upper arm in the upper arm's frame).
  auto median_flexion = [&](const SegmentArray<SensorAxes>& axes, ImuSegment parent, ImuSegment child) {
    std::vector<double> v;
    const SegmentArray<Eigen::Quaterniond> c = heading_alignment(q[cal.static_end - 1], axes);
    for (std::size_t k = walk_start; k < walk_end; k += 2) {
      const Eigen::Quaterniond qp = c[index(parent)] * q[k][index(parent)];
      const Eigen::Quaterniond qc = c[index(child)] * q[k][index(child)];
      const SegmentAxes frame =
          segment_axes(qp * axes[index(parent)].proximal, qp * axes[index(parent)].lateral);
      const double f = flexion_in_deg(frame, -(qc * axes[index(child)].proximal));
      if (std::isfinite(f)) v.push_back(f);
    }
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  auto flip_if = [&](ImuSegment seg, bool flip) {
    if (flip) cal.sensor[index(seg)].lateral *= -1.0;
  };
  {
    SegmentArray<SensorAxes> other = cal.sensor;
    other[index(ImuSegment::kPelvis)].lateral *= -1.0;
    flip_if(ImuSegment::kPelvis, median_flexion(other, ImuSegment::kPelvis, ImuSegment::kThigh) <
                                     median_flexion(cal.sensor, ImuSegment::kPelvis, ImuSegment::kThigh));
  }
  {
    const Eigen::Vector3d at =
        cal.sensor[index(ImuSegment::kThorax)].lateral.cross(cal.sensor[index(ImuSegment::kThorax)].proximal);
    const Eigen::Vector3d ap =
        cal.sensor[index(ImuSegment::kPelvis)].lateral.cross(cal.sensor[index(ImuSegment::kPelvis)].proximal);
    double together = 0.0;
    for (std::size_t k = walk_start; k < walk_end; ++k)
      together += free_acc(k, ImuSegment::kThorax).dot(at) * free_acc(k, ImuSegment::kPelvis).dot(ap);
    flip_if(ImuSegment::kThorax, together < 0.0);
  }
  {
    SegmentArray<SensorAxes> other = cal.sensor;
    other[index(ImuSegment::kForearm)].lateral *= -1.0;
    flip_if(ImuSegment::kForearm, median_flexion(other, ImuSegment::kThorax, ImuSegment::kForearm) >
                                      median_flexion(cal.sensor, ImuSegment::kThorax, ImuSegment::kForearm));
  }
  {
    SegmentArray<SensorAxes> other = cal.sensor;
    other[index(ImuSegment::kUpperArm)].lateral *= -1.0;
    flip_if(ImuSegment::kUpperArm,
            median_flexion(other, ImuSegment::kUpperArm, ImuSegment::kForearm) <
                median_flexion(cal.sensor, ImuSegment::kUpperArm, ImuSegment::kForearm));
  }
  return cal;
}

}  // namespace rehab::imu
