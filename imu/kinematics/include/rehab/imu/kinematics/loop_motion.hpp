// A skeleton walk looped to a longer duration, for long synthetic IMU streams (the drift run, docs/IMU.md):
// the walk plays once, then its stretch [seam_begin, seam_end) again and again, each copy turned about the
// up axis and moved so that it starts where the previous one ended (the heading and the root position
// continue; what does not continue exactly is the rest of the pose, the difference between the two seam
// frames, which the seam search makes small).
//
//   rehab::imu::SkeletonMotion walk = rehab::imu::skeleton_motion(rehab::io::read_bvh_motion(path, {}));
//   rehab::imu::LoopedMotion ten = rehab::imu::loop_motion(walk, 600.0);   // >= 600 s of walking
//   rehab::imu::SyntheticRecording rec = rehab::imu::synthesize(ten.motion, {});
//
// The seam: of the frame pairs (i, j), i in the walk's first third, j at least min_loop_s later, the one
// whose poses (every segment's rotation relative to the pelvis, and the pelvis's tilt) and their rates of
// change differ least. Throws InputError when the walk is shorter than 2 * min_loop_s or the duration is
// not positive and finite.
#pragma once

#include <cstddef>

#include "rehab/imu/kinematics/synth.hpp"

namespace rehab::imu {

struct LoopedMotion {
  SkeletonMotion motion;
  std::size_t seam_begin = 0;      // the walk's frame each copy starts at
  std::size_t seam_end = 0;        // the walk's frame each copy ends before
  double seam_mismatch_deg = 0.0;  // the largest segment rotation difference between the two seam frames
  std::size_t copies = 1;          // how many times the stretch plays after the walk itself
};

LoopedMotion loop_motion(const SkeletonMotion& walk, double duration_s, double min_loop_s = 2.0);

}  // namespace rehab::imu
