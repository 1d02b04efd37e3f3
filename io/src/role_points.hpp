// Shared by the skeleton readers (BVH, ASF/AMC): checking joint_map roles and turning the ten role points
// of each frame into the poses rehab::joint_flexion_deg takes. Private to rehab_io.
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

// What a reader knows about the segment that carries a role point (the bone ending at it): where the
// segment starts and its global rotation.
struct CarryingSegment {
  Eigen::Vector3d base;
  Eigen::Matrix3d rotation;
};

inline constexpr std::size_t kThoraxRole = 1;
inline constexpr std::size_t kLegHipRole = 7;
inline constexpr std::size_t kKneeRole = 8;

// One frame of forward kinematics as rehab::joint_flexion_deg takes it: the role points and the segments
// carrying `hip` (the pelvis), `thorax` (the thorax) and `knee` (the thigh).
inline SkeletonPose to_pose(const RolePoints& p, const CarryingSegment& pelvis, const CarryingSegment& thorax,
                            const CarryingSegment& thigh) {
  SkeletonPose s;
  s.pelvis_top = p[0];
  s.thorax_top = p[1];
  s.left_hip = p[2];
  s.right_hip = p[3];
  s.arm_shoulder = p[4];
  s.arm_elbow = p[5];
  s.arm_wrist = p[6];
  s.leg_hip = p[7];
  s.leg_knee = p[8];
  s.leg_ankle = p[9];
  s.thorax_base = thorax.base;
  s.pelvis_rotation = pelvis.rotation;
  s.thorax_rotation = thorax.rotation;
  s.thigh_rotation = thigh.rotation;
  return s;
}

// The whole trial's angles at once: the thigh and thorax frames use trial-wide averages.
inline void append_angles(const std::vector<SkeletonPose>& poses, const Eigen::Vector3d* pelvis_up_at_rest,
                          Trial* trial) {
  for (const std::array<double, 4>& angles : joint_flexion_deg(poses, pelvis_up_at_rest)) {
    for (std::size_t c = 0; c < kChannelCount; ++c) trial->angles_deg[c].push_back(angles[c]);
  }
}

// Uniform time base of `frames` samples; the trial starts at 0 as the Trial invariants require.
inline void fill_time(std::size_t frames, double rate_hz, Trial* trial) {
  trial->time_s.resize(frames);
  for (std::size_t i = 0; i < frames; ++i) trial->time_s[i] = static_cast<double>(i) / rate_hz;
}

}  // namespace rehab::io::detail
