#include "rehab/safety/joint_limits.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "rehab/core/error.hpp"

namespace rehab::safety {
namespace {

struct Field {
  const char* name;
  double JointLimits::*member;
};
constexpr std::array<Field, 6> kFields = {{
    {"min_position_deg", &JointLimits::min_position_deg},
    {"max_position_deg", &JointLimits::max_position_deg},
    {"soft_margin_deg", &JointLimits::soft_margin_deg},
    {"max_velocity_deg_s", &JointLimits::max_velocity_deg_s},
    {"max_acceleration_deg_s2", &JointLimits::max_acceleration_deg_s2},
    {"max_jerk_deg_s3", &JointLimits::max_jerk_deg_s3},
}};

}  // namespace

void check_joint_limits(const JointLimitSet& limits, const std::string& source) {
  for (std::size_t j = 0; j < kJoints; ++j) {
    const JointLimits& l = limits[j];
    const std::string at = source + ": joint_limits." + kJointNames[j] + ".";
    for (const Field& f : kFields)
      require(std::isfinite(l.*f.member), at + f.name + " is not a finite number");
    require(l.min_position_deg < l.max_position_deg, at + "min_position_deg must be < max_position_deg");
    require(l.soft_margin_deg >= 0.0 && l.soft_min_deg() < l.soft_max_deg(),
            at + "soft_margin_deg must be >= 0 and leave a soft range (2 x margin < max - min)");
    require(l.max_velocity_deg_s > 0.0, at + "max_velocity_deg_s must be > 0");
    require(l.max_acceleration_deg_s2 > 0.0, at + "max_acceleration_deg_s2 must be > 0");
    require(l.max_jerk_deg_s3 > 0.0, at + "max_jerk_deg_s3 must be > 0");
  }
}

JointLimitSet joint_limits_from_yaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ": not valid YAML: " + e.what());
  }
  require(root.IsMap() && root["joint_limits"] && root["joint_limits"].IsMap(),
          source + ": expected a map 'joint_limits' with entries hip and knee");
  const YAML::Node all = root["joint_limits"];
  for (const auto& kv : all) {
    const std::string name = kv.first.Scalar();
    require(name == kJointNames[kHip] || name == kJointNames[kKnee],
            source + ": joint_limits." + name + ": unknown joint (expected hip and knee)");
  }
  JointLimitSet limits{};
  for (std::size_t j = 0; j < kJoints; ++j) {
    const std::string at = source + ": joint_limits." + kJointNames[j];
    const YAML::Node joint = all[kJointNames[j]];
    require(joint && joint.IsMap(), at + " is missing (a map of its limits)");
    std::set<std::string> known;
    for (const Field& f : kFields) {
      known.insert(f.name);
      const YAML::Node v = joint[f.name];
      require(v && v.IsScalar(), at + "." + f.name + " is missing");
      try {
        limits[j].*f.member = v.as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(at + "." + f.name + ": '" + v.Scalar() + "' is not a number");
      }
    }
    for (const auto& kv : joint)
      require(known.count(kv.first.Scalar()) != 0, at + "." + kv.first.Scalar() + ": unknown field");
  }
  check_joint_limits(limits, source);
  return limits;
}

JointLimitSet load_joint_limits(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  require(static_cast<bool>(in), path + ": cannot open the joint limits file");
  std::ostringstream text;
  text << in.rdbuf();
  return joint_limits_from_yaml(text.str(), path);
}

double max_step_deg(const JointLimits& limits, double rate_hz) { return limits.max_velocity_deg_s / rate_hz; }

}  // namespace rehab::safety
