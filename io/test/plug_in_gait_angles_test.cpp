// The joint angle definitions of rehab/core/kinematics.hpp checked against a real reference: Vicon's
// Plug-in Gait, on the bundled BTK trials. Each file stores PiG's segment frames as points (origin O and
// the tips of its anterior A, left L and proximal P axes: PELO/PELA/PELL/PELP for the pelvis, LFEO.. for
// the left femur, ...) beside the angles PiG computed from them. Applying our definitions to PiG's own
// segment axes must give PiG's flexion angles: hip, knee and elbow to within 0.1 deg RMSE, the shoulder
// (where PiG's Euler sequence differs from a flexion-first one) to within 1.5 deg.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rehab/core/kinematics.hpp"
#include "rehab/io/formats.hpp"

namespace rehab {
namespace {

const std::string kDataDir = REHAB_DATA_DIR;

std::vector<std::string> segment_labels(const std::string& prefix) {
  return {prefix + "O", prefix + "A", prefix + "L", prefix + "P"};
}

// PiG's axes of segment `prefix` in frame f. PiG's thorax is the one segment whose L and P tips point
// right and down (checked on these files: TRXP - TRXO runs against PELP - PELO, TRXL against PELL), so
// its axes are turned 180 degrees about A to give the left/proximal axes our definitions use.
SegmentAxes pig_axes(const io::C3dPoints& c3d, const std::string& prefix, std::size_t f) {
  const Eigen::Vector3d o = c3d.xyz.at(prefix + "O")[f];
  const double turn = prefix == "TRX" ? -1.0 : 1.0;
  return segment_axes(turn * (c3d.xyz.at(prefix + "P")[f] - o), turn * (c3d.xyz.at(prefix + "L")[f] - o));
}

// Direction from the segment's proximal joint to its distal one: PiG's segment origin is at the distal
// joint and P points back up the segment.
Eigen::Vector3d pig_distal(const io::C3dPoints& c3d, const std::string& prefix, std::size_t f) {
  return c3d.xyz.at(prefix + "O")[f] - c3d.xyz.at(prefix + "P")[f];
}

struct ChannelError {
  double sum_squares = 0.0;
  std::size_t count = 0;
  void add(double ours, double pig) {
    if (!std::isfinite(ours) || !std::isfinite(pig)) return;
    sum_squares += (ours - pig) * (ours - pig);
    ++count;
  }
  double rmse() const { return std::sqrt(sum_squares / static_cast<double>(count)); }
};

TEST(PlugInGaitAngles, OurDefinitionsOnPigSegmentsReproducePigFlexion) {
  std::vector<std::string> labels = {"LHipAngles", "LKneeAngles", "RShoulderAngles", "RElbowAngles"};
  for (const char* prefix : {"PEL", "LFE", "LTI", "TRX", "RHU", "RRA"}) {
    for (const std::string& l : segment_labels(prefix)) labels.push_back(l);
  }
  ChannelError hip, knee, shoulder, elbow;
  for (const char* file :
       {"PiG_Motion-FlatFoot-Full.c3d", "PiG_Motion-FlatFoot-One.c3d", "PiG_Motion-FlatFoot-Hole.c3d"}) {
    const io::C3dPoints c3d = io::read_c3d_points(kDataDir + "/btkdata-pig/" + file, labels);
    for (std::size_t f = 0; f < c3d.frames; ++f) {
      hip.add(flexion_in_deg(pig_axes(c3d, "PEL", f), pig_distal(c3d, "LFE", f)),
              c3d.xyz.at("LHipAngles")[f].x());
      knee.add(-flexion_in_deg(pig_axes(c3d, "LFE", f), pig_distal(c3d, "LTI", f)),
               c3d.xyz.at("LKneeAngles")[f].x());
      shoulder.add(flexion_in_deg(pig_axes(c3d, "TRX", f), pig_distal(c3d, "RHU", f)),
                   c3d.xyz.at("RShoulderAngles")[f].x());
      elbow.add(included_angle_deg(pig_distal(c3d, "RHU", f), pig_distal(c3d, "RRA", f)),
                c3d.xyz.at("RElbowAngles")[f].x());
    }
  }
  std::printf("RMSE vs Plug-in Gait over %zu frames: hip %.2e, knee %.2e, shoulder %.3f, elbow %.2e deg\n",
              hip.count, hip.rmse(), knee.rmse(), shoulder.rmse(), elbow.rmse());
  EXPECT_EQ(hip.count, 890u);  // 315 + 255 + 320 frames, no gaps
  EXPECT_EQ(shoulder.count, 890u);
  EXPECT_LE(hip.rmse(), 0.1);
  EXPECT_LE(knee.rmse(), 0.1);
  EXPECT_LE(elbow.rmse(), 0.1);
  EXPECT_LE(shoulder.rmse(), 1.5);
}

}  // namespace
}  // namespace rehab
