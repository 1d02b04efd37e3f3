// Shared by the skeleton readers (BVH, ASF/AMC): checking joint_map roles and turning the ten role points
// of one frame into the angles of rehab::sagittal_flexion_deg. Private to rehab_io.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "rehab/core/error.hpp"
#include "rehab/core/kinematics.hpp"
#include "rehab/core/trial.hpp"
#include "rehab/io/skeleton.hpp"
#include "text_input.hpp"

namespace rehab::io::detail {

using RolePoints = std::array<Eigen::Vector3d, kRoleCount>;

inline std::string role_list() {
  std::vector<std::string> roles(kSkeletonRoles.begin(), kSkeletonRoles.end());
  return join(roles);
}

// A misspelt role would otherwise be silently ignored and the default joint used.
inline void check_joint_map_roles(const std::string& path,
                                  const std::map<std::string, std::string>& joint_map) {
  for (const auto& [role, name] : joint_map) {
    bool known = false;
    for (const char* r : kSkeletonRoles) known = known || role == r;
    if (!known) fail(path, "joint_map: unknown role " + quote_text(role) + "; roles are " + role_list());
    if (name.empty()) fail(path, "joint_map: role '" + role + "' has an empty joint name");
  }
}

inline SkeletonPoints to_skeleton_points(const RolePoints& p) {
  SkeletonPoints s;
  s.pelvis = p[0];
  s.thorax = p[1];
  s.left_hip = p[2];
  s.right_hip = p[3];
  s.arm_shoulder = p[4];
  s.arm_elbow = p[5];
  s.arm_wrist = p[6];
  s.leg_hip = p[7];
  s.leg_knee = p[8];
  s.leg_ankle = p[9];
  return s;
}

inline void append_angles(const RolePoints& points, Trial* trial) {
  const std::array<double, 4> angles = sagittal_flexion_deg(to_skeleton_points(points));
  for (std::size_t c = 0; c < kChannelCount; ++c) trial->angles_deg[c].push_back(angles[c]);
}

// Uniform time base of `frames` samples; the trial starts at 0 as the Trial invariants require.
inline void fill_time(std::size_t frames, double rate_hz, Trial* trial) {
  trial->time_s.resize(frames);
  for (std::size_t i = 0; i < frames; ++i) trial->time_s[i] = static_cast<double>(i) / rate_hz;
}

}  // namespace rehab::io::detail
