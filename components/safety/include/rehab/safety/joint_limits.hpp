// The motion envelope of the driven joints (hip, knee): hard position limits, a soft margin inside them, and
// velocity, acceleration and jerk limits. One file holds them for the whole rig
// (components/config/joint_limits.yaml); the actuator bridge's limiter and the mapper's model check read it.
//
//   rehab::safety::JointLimitSet limits =
//       rehab::safety::load_joint_limits("components/config/joint_limits.yaml");   // InputError if bad
//   double lo = limits[rehab::safety::kHip].soft_min_deg();
//
// Degrees and seconds throughout (the file's field names end in _deg, _deg_s, ...).
#pragma once

#include <array>
#include <cstddef>
#include <string>

namespace rehab::safety {

inline constexpr std::size_t kJoints = 2;
inline constexpr std::size_t kHip = 0;
inline constexpr std::size_t kKnee = 1;
inline constexpr std::array<const char*, kJoints> kJointNames = {"hip", "knee"};

struct JointLimits {
  double min_position_deg = 0.0;
  double max_position_deg = 0.0;
  double soft_margin_deg = 0.0;
  double max_velocity_deg_s = 0.0;
  double max_acceleration_deg_s2 = 0.0;
  double max_jerk_deg_s3 = 0.0;

  double soft_min_deg() const { return min_position_deg + soft_margin_deg; }
  double soft_max_deg() const { return max_position_deg - soft_margin_deg; }
  bool within(double position_deg) const {
    return position_deg >= min_position_deg && position_deg <= max_position_deg;
  }
};

using JointLimitSet = std::array<JointLimits, kJoints>;
using JointVector = std::array<double, kJoints>;

// Throws InputError naming `source`, the joint and the field for a non-finite value, min >= max, a negative
// margin or one that leaves no soft range, or a velocity, acceleration or jerk limit that is not > 0.
void check_joint_limits(const JointLimitSet& limits, const std::string& source);

// The `joint_limits:` map of a YAML file (hip and knee, every field of JointLimits, nothing else), checked.
// InputError naming the file and the field for anything missing, unknown or out of range.
JointLimitSet joint_limits_from_yaml(const std::string& text, const std::string& source);
JointLimitSet load_joint_limits(const std::string& path);

// Degrees per control period the velocity limit allows: the largest step between two setpoints at `rate_hz`
// that a joint can follow.
double max_step_deg(const JointLimits& limits, double rate_hz);

}  // namespace rehab::safety
