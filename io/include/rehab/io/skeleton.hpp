// Which skeleton joints (BVH) or bones (ASF/AMC) give the points the four sagittal angles are computed from.
//
//   for (const auto& preset : rehab::io::bvh_skeleton_presets()) std::cout << preset.name << "\n";
//   auto names = rehab::io::bvh_role_candidates(rehab::io::bvh_skeleton_presets()[0],
//   rehab::Side::kRightArmLeftLeg);
//   // names["knee"] == {"LowerLeg_L"}
//
// A role is one of kSkeletonRoles; LoadOptions::joint_map replaces the name(s) of any role. The meaning of
// each role and the angle definitions are in docs/ANGLES.md.
#pragma once

#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "rehab/core/trial.hpp"

namespace rehab::io {

// The points a skeleton must provide: trunk (pelvis, thorax), hip centres for the lateral axis, the driving
// arm's shoulder, elbow, wrist and the driven leg's hip, knee, ankle. Indices match kSkeletonRoles.
inline constexpr std::size_t kRoleCount = 10;
inline constexpr std::array<const char*, kRoleCount> kSkeletonRoles = {
    "pelvis", "thorax", "left_hip", "right_hip", "shoulder", "elbow", "wrist", "hip", "knee", "ankle"};

// Joint names of one body side in a BVH skeleton. A BVH joint's position is where its bone starts.
struct BvhLimbJoints {
  std::string shoulder, elbow, wrist;  // upper arm, forearm, hand joints
  std::string hip, knee, ankle;        // thigh, shank, foot joints
};

struct BvhSkeletonPreset {
  std::string name;                 // "bandai-namco", "cmu-motionbuilder", "mixamo", "smpl", "poser"
  std::vector<std::string> pelvis;  // candidates, the first one present in the file is used
  std::vector<std::string> thorax;
  BvhLimbJoints left, right;
};

// In detection order: read_bvh uses the first preset whose every role is present (after joint_map).
const std::vector<BvhSkeletonPreset>& bvh_skeleton_presets();

// Role -> candidate joint names for one side (the arm roles come from the driving arm, the leg roles from
// the driven leg; left_hip/right_hip always from the left/right leg).
std::map<std::string, std::vector<std::string>> bvh_role_candidates(const BvhSkeletonPreset& preset,
                                                                    Side side);

// ASF/AMC: where on its bone a role's point lies.
struct AsfBonePoint {
  std::string bone;  // bone name; "root" is the root (its start and end are the root position)
  bool at_end;       // true: where the bone ends (its tip), false: where it starts (= its parent's end)
};

// Role -> bone points for the CMU/Vicon ASF naming (lhumerus, rfemur, ...), the first one present in the
// skeleton is used. A joint_map entry replaces the bone name of the first candidate and keeps its
// start/end choice: knee=myfemur means "where myfemur ends".
std::map<std::string, std::vector<AsfBonePoint>> asf_role_candidates(Side side);

}  // namespace rehab::io
