#include "rehab/safety/joint_limits.hpp"

#include <gtest/gtest.h>

#include <string>

#include "rehab/core/error.hpp"

namespace rehab::safety {
namespace {

const char* const kGood = R"(joint_limits:
  hip: {min_position_deg: -30, max_position_deg: 60, soft_margin_deg: 2, max_velocity_deg_s: 400,
        max_acceleration_deg_s2: 6000, max_jerk_deg_s3: 400000}
  knee: {min_position_deg: -5, max_position_deg: 80, soft_margin_deg: 2, max_velocity_deg_s: 600,
         max_acceleration_deg_s2: 10000, max_jerk_deg_s3: 600000}
)";

std::string error_of(const std::string& text) {
  try {
    joint_limits_from_yaml(text, "limits.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

TEST(JointLimits, TheRigFileLoads) {
  const JointLimitSet l = load_joint_limits(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml");
  EXPECT_LT(l[kHip].min_position_deg, l[kHip].max_position_deg);
  EXPECT_GT(l[kKnee].max_jerk_deg_s3, 0.0);
}

TEST(JointLimits, ParsesEveryField) {
  const JointLimitSet l = joint_limits_from_yaml(kGood, "limits.yaml");
  EXPECT_EQ(l[kHip].min_position_deg, -30.0);
  EXPECT_EQ(l[kKnee].max_velocity_deg_s, 600.0);
  EXPECT_EQ(l[kKnee].soft_max_deg(), 78.0);
  EXPECT_DOUBLE_EQ(max_step_deg(l[kHip], 100.0), 4.0);
}

TEST(JointLimits, EveryBadFileIsAnErrorNamingTheField) {
  EXPECT_NE(error_of("[").find("limits.yaml: not valid YAML"), std::string::npos);
  EXPECT_NE(error_of("other: 1").find("expected a map 'joint_limits'"), std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, "hip:", "ankle:")).find("joint_limits.ankle: unknown joint"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, "max_jerk_deg_s3: 400000", "max_jerk_deg_s3: fast"))
                .find("joint_limits.hip.max_jerk_deg_s3: 'fast' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, ", max_jerk_deg_s3: 400000", "")).find("hip.max_jerk_deg_s3 is missing"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, "soft_margin_deg: 2,", "soft_margin_deg: 2, colour: red,"))
                .find("joint_limits.hip.colour: unknown field"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, "max_position_deg: 60", "max_position_deg: -40"))
                .find("hip.min_position_deg must be < max_position_deg"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, "soft_margin_deg: 2", "soft_margin_deg: 45")).find("soft_margin_deg"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, "max_velocity_deg_s: 600", "max_velocity_deg_s: -1"))
                .find("knee.max_velocity_deg_s must be > 0"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kGood, "max_velocity_deg_s: 600", "max_velocity_deg_s: .nan"))
                .find("knee.max_velocity_deg_s is not a finite number"),
            std::string::npos);
  EXPECT_THROW(load_joint_limits("/nonexistent/limits.yaml"), InputError);
}

}  // namespace
}  // namespace rehab::safety
