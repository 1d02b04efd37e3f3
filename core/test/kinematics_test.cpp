#include "rehab/core/kinematics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

namespace rehab {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTolDeg = 1e-9;

double rad(double deg) { return deg * kPi / 180.0; }

// Body frame: x = the person's left, y = up, z = forward (right-handed: left x up = forward). A segment at
// sagittal angle theta points down when theta = 0 and forward when theta = +90.
Eigen::Vector3d sagittal_direction(double theta_deg) {
  return {0.0, -std::cos(rad(theta_deg)), std::sin(rad(theta_deg))};
}

// Rotation about the lateral (x) axis that tips "up" towards "forward" by `deg` (a forward lean).
Eigen::Matrix3d lean(double deg) {
  return Eigen::AngleAxisd(rad(deg), Eigen::Vector3d::UnitX()).toRotationMatrix();
}

struct Planted {
  double shoulder = 0, elbow = 0, hip = 0, knee = 0;
  double pelvis_tilt = 0;  // pelvis leaning forward, degrees
  double trunk_lean = 0;   // thorax leaning forward, degrees
};

// The right arm drives, the left leg is driven; the segment rotations are those that carry an upright
// skeleton into the pose, so each segment's lateral axis stays the body's x.
SkeletonPose pose(const Planted& a) {
  SkeletonPose p;
  const Eigen::Vector3d mid_hip(0.0, 95.0, 0.0);
  const Eigen::Matrix3d pelvis = lean(a.pelvis_tilt);
  p.left_hip = mid_hip + pelvis * Eigen::Vector3d(10.0, 0.0, 0.0);
  p.right_hip = mid_hip + pelvis * Eigen::Vector3d(-10.0, 0.0, 0.0);
  p.pelvis_top = mid_hip + pelvis * Eigen::Vector3d(0.0, 8.0, 0.0);
  p.pelvis_rotation = pelvis;
  p.thorax_rotation = lean(a.trunk_lean);
  p.thorax_base = p.pelvis_top + Eigen::Vector3d(0.0, 30.0, 0.0);
  p.thorax_top = p.thorax_base + p.thorax_rotation * Eigen::Vector3d(0.0, 20.0, 0.0);
  p.arm_shoulder = p.thorax_top + p.thorax_rotation * Eigen::Vector3d(-18.0, -3.0, 0.0);
  // Flexion is relative to the proximal segment: a segment hanging plumb is flexed by the forward lean of
  // the segment above it.
  const double arm = a.shoulder - a.trunk_lean;
  p.arm_elbow = p.arm_shoulder + 30.0 * sagittal_direction(arm);
  p.arm_wrist = p.arm_elbow + 25.0 * sagittal_direction(arm + a.elbow);
  const double thigh = a.hip - a.pelvis_tilt;
  p.leg_hip = p.left_hip;
  p.leg_knee = p.leg_hip + 40.0 * sagittal_direction(thigh);
  p.leg_ankle = p.leg_knee + 40.0 * sagittal_direction(thigh - a.knee);
  p.thigh_rotation = lean(-thigh);  // carries a plumb thigh to sagittal angle `thigh`
  return p;
}

SkeletonPose transformed(const SkeletonPose& p, const Eigen::Affine3d& t) {
  const Eigen::Matrix3d r = t.rotation();
  SkeletonPose q = p;
  for (Eigen::Vector3d SkeletonPose::*point :
       {&SkeletonPose::pelvis_top, &SkeletonPose::left_hip, &SkeletonPose::right_hip,
        &SkeletonPose::thorax_base, &SkeletonPose::thorax_top, &SkeletonPose::arm_shoulder,
        &SkeletonPose::arm_elbow, &SkeletonPose::arm_wrist, &SkeletonPose::leg_hip, &SkeletonPose::leg_knee,
        &SkeletonPose::leg_ankle}) {
    q.*point = t * (p.*point);
  }
  q.pelvis_rotation = r * p.pelvis_rotation;
  q.thorax_rotation = r * p.thorax_rotation;
  q.thigh_rotation = r * p.thigh_rotation;
  return q;
}

std::array<double, 4> angles_of(const SkeletonPose& p) { return joint_flexion_deg({p}).front(); }

// NaN in `expected` means the channel must be NaN.
void expect_angles(const std::array<double, 4>& actual, const std::array<double, 4>& expected,
                   double tolerance = kTolDeg) {
  for (std::size_t i = 0; i < 4; ++i) {
    if (std::isnan(expected[i])) {
      EXPECT_TRUE(std::isnan(actual[i])) << "channel " << i << " is " << actual[i];
    } else {
      EXPECT_NEAR(actual[i], expected[i], tolerance) << "channel " << i;
    }
  }
}

TEST(SegmentAxes, AreOrthonormalRightHandedWithProximalExact) {
  const SegmentAxes a = segment_axes({0.1, 2.0, 0.3}, {5.0, 1.0, -0.2});
  EXPECT_NEAR(a.proximal.dot(Eigen::Vector3d(0.1, 2.0, 0.3).normalized()), 1.0, 1e-12);
  EXPECT_NEAR(a.left.dot(a.proximal), 0.0, 1e-12);
  EXPECT_NEAR(a.left.norm(), 1.0, 1e-12);
  EXPECT_NEAR((a.anterior - a.left.cross(a.proximal)).norm(), 0.0, 1e-12);
  EXPECT_GT(a.left.x(), 0.9);  // still points where the hint did
}

TEST(SegmentAxes, ParallelOrZeroDirectionsGiveNaN) {
  EXPECT_FALSE(segment_axes({0, 1, 0}, {0, 2, 0}).anterior.allFinite());
  EXPECT_FALSE(segment_axes({0, 0, 0}, {1, 0, 0}).left.allFinite());
  EXPECT_FALSE(segment_axes({0, 1, 0}, {std::nan(""), 0, 0}).proximal.allFinite());
}

TEST(FlexionIn, ZeroHangingPositiveForwardNegativeBehindNaNSideways) {
  const SegmentAxes upright = segment_axes({0, 1, 0}, {1, 0, 0});
  EXPECT_NEAR(flexion_in_deg(upright, sagittal_direction(0)), 0.0, kTolDeg);
  EXPECT_NEAR(flexion_in_deg(upright, sagittal_direction(35)), 35.0, kTolDeg);
  EXPECT_NEAR(flexion_in_deg(upright, sagittal_direction(-20)), -20.0, kTolDeg);
  EXPECT_NEAR(flexion_in_deg(upright, sagittal_direction(30) + Eigen::Vector3d(3, 0, 0)), 30.0, kTolDeg);
  EXPECT_TRUE(std::isnan(flexion_in_deg(upright, {1, 0, 0})));
  EXPECT_TRUE(std::isnan(flexion_in_deg(upright, {0, 0, 0})));
}

TEST(IncludedAngle, IsTheThreeDimensionalAngleEvenNearStraight) {
  EXPECT_NEAR(included_angle_deg({0, -1, 0}, {0, -1, 0}), 0.0, kTolDeg);
  EXPECT_NEAR(included_angle_deg({0, -1, 0}, {1, 0, 1}), 90.0, kTolDeg);
  EXPECT_NEAR(included_angle_deg({0, -1, 0}, {0, 1, 0}), 180.0, kTolDeg);
  EXPECT_NEAR(included_angle_deg({1, 0, 0}, {std::cos(rad(1e-4)), std::sin(rad(1e-4)), 0}), 1e-4, 1e-10);
  EXPECT_TRUE(std::isnan(included_angle_deg({0, 0, 0}, {1, 0, 0})));
}

TEST(JointFlexion, StandingPoseIsZeroEverywhere) { expect_angles(angles_of(pose({})), {0, 0, 0, 0}); }

TEST(JointFlexion, RoundTripsPlantedAngles) {
  for (double shoulder : {-50.0, -10.0, 0.0, 35.0, 80.0}) {
    for (double elbow : {0.0, 20.0, 90.0, 130.0}) {
      for (double hip : {-20.0, 0.0, 15.0, 40.0}) {
        for (double knee : {-5.0, 0.0, 60.0, 110.0}) {
          expect_angles(angles_of(pose({shoulder, elbow, hip, knee})), {shoulder, elbow, hip, knee}, 1e-9);
        }
      }
    }
  }
}

TEST(JointFlexion, HipIsThighInThePelvisFrameSoTrunkLeanDoesNotAddToIt) {
  // The old trunk-axis hip rose by the lean; an exoskeleton's hip joint sits between pelvis and thigh.
  expect_angles(angles_of(pose({0, 0, 15, 30, 0, 20})), {0, 0, 15, 30});
}

TEST(JointFlexion, PelvisTiltMovesTheFrameTheHipIsMeasuredIn) {
  expect_angles(angles_of(pose({10, 20, 25, 40, 12, 0})), {10, 20, 25, 40});
  // Same thigh in space, pelvis tilted 12 degrees forward: 12 degrees more hip flexion (anterior tilt
  // flexes the hip, as in Plug-in Gait).
  SkeletonPose p = pose({0, 0, 25, 0, 0, 0});
  const SkeletonPose tilted = pose({0, 0, 37, 0, 12, 0});
  p.left_hip = tilted.left_hip;
  p.right_hip = tilted.right_hip;
  p.pelvis_top = tilted.pelvis_top;
  EXPECT_NEAR(angles_of(p)[2], 37.0, 1e-9);
}

TEST(JointFlexion, PelvisUpAxisFromTheRestPoseWhenGiven) {
  // A skeleton standing at rest with its pelvis's up axis along y, carried by the pelvis's rotation.
  SkeletonPose p = pose({0, 0, 20, 10, 12, 0});
  p.pelvis_top = 0.5 * (p.left_hip + p.right_hip);  // root on the hip line: the points give no up axis
  const Eigen::Vector3d up(0.0, 1.0, 0.0);
  expect_angles(joint_flexion_deg({p}, &up).front(), {0, 0, 20, 10});
}

TEST(JointFlexion, RootOnTheHipLineFallsBackToTheMeanTrunkAxisInThePelvis) {
  // Trunk upright, thigh 20 degrees forward in space, pelvis tilted 10 then 20 degrees: the pelvis frame
  // follows the pelvis's rotation, its neutral is the trial's mean trunk posture (pelvis tilt 15).
  std::vector<SkeletonPose> poses;
  for (double tilt : {10.0, 20.0}) {
    SkeletonPose p = pose({0, 0, 20 + tilt, 0, tilt, 0});
    p.pelvis_top = 0.5 * (p.left_hip + p.right_hip);
    p.thorax_top = p.pelvis_top + Eigen::Vector3d(0.0, 50.0, 0.0);
    poses.push_back(p);
  }
  const std::vector<std::array<double, 4>> a = joint_flexion_deg(poses);
  EXPECT_NEAR(a[0][2], 20.0 - 5.0, 1e-9);
  EXPECT_NEAR(a[1][2], 20.0 + 5.0, 1e-9);
}

TEST(JointFlexion, ShoulderIsUpperArmInTheThoraxFrame) {
  expect_angles(angles_of(pose({-25, 10, 5, 5, 0, 15})), {-25, 10, 5, 5});
}

TEST(JointFlexion, ElbowIsTheThreeDimensionalAngleNotASagittalProjection) {
  // Forearm bent 60 degrees in the arm's frontal plane (towards the body's midline): no sagittal change,
  // yet the elbow is bent 60 degrees.
  SkeletonPose p = pose({});
  p.arm_wrist = p.arm_elbow + 25.0 * Eigen::Vector3d(std::sin(rad(60)), -std::cos(rad(60)), 0.0);
  EXPECT_NEAR(angles_of(p)[1], 60.0, 1e-9);
}

TEST(JointFlexion, KneeIsShankInTheThighFrameAboutTheKneesHinge) {
  // A thigh turned 20 degrees about its long axis, the knee bending in the turned thigh's own sagittal
  // plane: the thigh's lateral axis is the hinge the knee bends about, so the knee angle is the bend (a
  // frame from the pelvis's lateral axis would read 28.5 instead of 30 degrees).
  std::vector<SkeletonPose> poses;
  for (double knee : {0.0, 30.0, 60.0}) {
    SkeletonPose p = pose({0, 0, 0, 0});
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(rad(20), Eigen::Vector3d::UnitY()).toRotationMatrix();
    p.thigh_rotation = turn;
    p.leg_ankle = p.leg_knee + 40.0 * (turn * sagittal_direction(-knee));
    poses.push_back(p);
  }
  const std::vector<std::array<double, 4>> a = joint_flexion_deg(poses);
  EXPECT_NEAR(a[0][3], 0.0, 1e-9);
  EXPECT_NEAR(a[1][3], 30.0, 1e-9);
  EXPECT_NEAR(a[2][3], 60.0, 1e-9);
}

TEST(JointFlexion, InvariantToGlobalRotationTranslationAndScale) {
  const SkeletonPose base = pose({25, 40, 18, 35, 8, 6});
  const std::array<double, 4> expected = {25, 40, 18, 35};
  for (double scale : {0.01, 1.0, 1000.0}) {
    const std::vector<Eigen::Vector3d> axes = {
        {0.3, -1.0, 0.5}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()};
    for (const Eigen::Vector3d& axis : axes) {
      Eigen::Affine3d t = Eigen::Affine3d::Identity();
      t.translate(Eigen::Vector3d(-543.3, 12.0, 1e3));
      t.rotate(Eigen::AngleAxisd(rad(73), axis.normalized()));
      t.scale(scale);
      expect_angles(angles_of(transformed(base, t)), expected, 1e-8);
    }
  }
}

TEST(JointFlexion, CoincidentHipsGiveNaNForTheHipOnly) {
  SkeletonPose p = pose({10, 20, 30, 40});
  p.right_hip = p.left_hip;
  // The other frames' lateral axes come from the trial's other poses.
  expect_angles(joint_flexion_deg({pose({10, 20, 30, 40}), p})[1], {10, 20, std::nan(""), 40});
}

TEST(JointFlexion, NoPelvisFrameAnywhereLeavesOnlyTheElbowAndTheBentKnee) {
  SkeletonPose p = pose({10, 20, 30, 40});
  p.right_hip = p.left_hip;
  const std::array<double, 4> a = angles_of(p);
  EXPECT_TRUE(std::isnan(a[0]));  // the thorax's lateral axis is the pelvis's
  EXPECT_NEAR(a[1], 20.0, kTolDeg);
  EXPECT_TRUE(std::isnan(a[2]));
  EXPECT_NEAR(a[3], 40.0, kTolDeg);  // the knee's own hinge
}

TEST(JointFlexion, CoincidentShoulderAndElbowGiveNaNForTheArmOnly) {
  SkeletonPose p = pose({10, 20, 30, 40});
  p.arm_elbow = p.arm_shoulder;
  const std::array<double, 4> a = angles_of(p);
  EXPECT_TRUE(std::isnan(a[0]));
  EXPECT_TRUE(std::isnan(a[1]));
  EXPECT_NEAR(a[2], 30.0, kTolDeg);
  EXPECT_NEAR(a[3], 40.0, kTolDeg);
}

TEST(JointFlexion, CoincidentKneeAndAnkleGiveNaNForTheKneeOnly) {
  SkeletonPose p = pose({10, 20, 30, 40});
  p.leg_ankle = p.leg_knee;
  const std::array<double, 4> a = angles_of(p);
  EXPECT_NEAR(a[0], 10.0, kTolDeg);
  EXPECT_NEAR(a[1], 20.0, kTolDeg);
  EXPECT_NEAR(a[2], 30.0, kTolDeg);
  EXPECT_TRUE(std::isnan(a[3]));
}

TEST(JointFlexion, NaNInOneFrameLeavesTheOthersAlone) {
  SkeletonPose gap = pose({10, 20, 30, 40});
  gap.leg_knee.x() = std::nan("");
  gap.thigh_rotation(0, 0) = std::nan("");
  const std::vector<std::array<double, 4>> a = joint_flexion_deg({pose({10, 20, 30, 40}), gap});
  expect_angles(a[0], {10, 20, 30, 40});
  EXPECT_NEAR(a[1][0], 10.0, kTolDeg);
  EXPECT_TRUE(std::isnan(a[1][2]));
  EXPECT_TRUE(std::isnan(a[1][3]));
}

}  // namespace
}  // namespace rehab
