// The looped walk: long enough, continuous at every seam (the root moves by no more than its largest
// step within the walk, the segments turn by no more than the seam mismatch plus a frame's turn), the
// copies are the walk's own frames turned about the up axis; bad durations and short walks refused.
#include "rehab/imu/kinematics/loop_motion.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/imu/kinematics/from_bvh.hpp"

namespace rehab::imu {
namespace {

const std::string kWalk = std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_003.bvh";

double turn_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

TEST(LoopMotion, IsLongEnoughAndContinuousAtEverySeam) {
  const SkeletonMotion walk = skeleton_motion(io::read_bvh_motion(kWalk, {}));
  const LoopedMotion looped = loop_motion(walk, 60.0);
  const SkeletonMotion& m = looped.motion;
  EXPECT_GE(static_cast<double>(m.poses.size() - 1) / m.rate_hz, 60.0);
  EXPECT_GE(looped.copies, 5u);
  EXPECT_GE(looped.seam_end - looped.seam_begin, static_cast<std::size_t>(2.0 * walk.rate_hz));
  std::printf("seam %zu..%zu of %zu frames, mismatch %.2f deg, %zu copies\n", looped.seam_begin,
              looped.seam_end, walk.poses.size(), looped.seam_mismatch_deg, looped.copies);
  // The largest root step and segment turn between frames within the walk itself.
  double max_step = 0.0, max_turn = 0.0;
  for (std::size_t k = 1; k < walk.poses.size(); ++k) {
    max_step = std::max(max_step, (walk.poses[k].pelvis_top - walk.poses[k - 1].pelvis_top).norm());
    for (std::size_t s = 0; s < kImuSegmentCount; ++s)
      max_turn = std::max(max_turn, turn_deg(walk.rotations[k][s], walk.rotations[k - 1][s]));
  }
  for (std::size_t k = 1; k < m.poses.size(); ++k) {
    ASSERT_LE((m.poses[k].pelvis_top - m.poses[k - 1].pelvis_top).norm(), 1.5 * max_step) << "frame " << k;
    for (std::size_t s = 0; s < kImuSegmentCount; ++s)
      ASSERT_LE(turn_deg(m.rotations[k][s], m.rotations[k - 1][s]),
                max_turn + 2.0 * looped.seam_mismatch_deg + 1.0)
          << "frame " << k << " segment " << s;
  }
  // A copy's frame is the walk's frame turned rigidly: the segments' relative rotations are the walk's.
  const std::size_t k = looped.seam_end + 10;  // the first copy's 11th frame
  const std::size_t w = looped.seam_begin + 10;
  const std::size_t pelvis = index(ImuSegment::kPelvis);
  for (std::size_t s = 0; s < kImuSegmentCount; ++s) {
    EXPECT_LT(turn_deg(m.rotations[k][pelvis].transpose() * m.rotations[k][s],
                       walk.rotations[w][pelvis].transpose() * walk.rotations[w][s]),
              1e-9);
  }
}

TEST(LoopMotion, RefusesABadDurationAndAShortWalk) {
  const SkeletonMotion walk = skeleton_motion(io::read_bvh_motion(kWalk, {}));
  EXPECT_THROW(loop_motion(walk, 0.0), InputError);
  EXPECT_THROW(loop_motion(walk, std::nan("")), InputError);
  SkeletonMotion short_walk = walk;
  short_walk.poses.resize(20);
  short_walk.rotations.resize(20);
  EXPECT_THROW(loop_motion(short_walk, 60.0), InputError);
}

}  // namespace
}  // namespace rehab::imu
