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

// Planted body frame: x = the person's left, y = up, z = forward (right-handed: left x up = forward).
// A segment at sagittal angle theta points down when theta = 0 and forward when theta = +90.
Eigen::Vector3d sagittal_direction(double theta_deg) {
  return {0.0, -std::cos(rad(theta_deg)), std::sin(rad(theta_deg))};
}

// The right arm drives, the left leg is driven; joint angles as documented in kinematics.hpp.
SkeletonPoints pose(double shoulder_deg, double elbow_deg, double hip_deg, double knee_deg) {
  SkeletonPoints p;
  p.pelvis = {0.0, 100.0, 0.0};
  p.thorax = {0.0, 150.0, 0.0};
  p.left_hip = {10.0, 95.0, 0.0};
  p.right_hip = {-10.0, 95.0, 0.0};
  p.arm_shoulder = {-18.0, 145.0, 0.0};
  p.arm_elbow = p.arm_shoulder + 30.0 * sagittal_direction(shoulder_deg);
  p.arm_wrist = p.arm_elbow + 25.0 * sagittal_direction(shoulder_deg + elbow_deg);
  p.leg_hip = p.left_hip;
  p.leg_knee = p.leg_hip + 40.0 * sagittal_direction(hip_deg);
  p.leg_ankle = p.leg_knee + 40.0 * sagittal_direction(hip_deg - knee_deg);
  return p;
}

SkeletonPoints transformed(const SkeletonPoints& p, const Eigen::Affine3d& t) {
  SkeletonPoints q;
  q.pelvis = t * p.pelvis;
  q.thorax = t * p.thorax;
  q.left_hip = t * p.left_hip;
  q.right_hip = t * p.right_hip;
  q.arm_shoulder = t * p.arm_shoulder;
  q.arm_elbow = t * p.arm_elbow;
  q.arm_wrist = t * p.arm_wrist;
  q.leg_hip = t * p.leg_hip;
  q.leg_knee = t * p.leg_knee;
  q.leg_ankle = t * p.leg_ankle;
  return q;
}

void expect_angles(const std::array<double, 4>& actual, const std::array<double, 4>& expected,
                   double tolerance = kTolDeg) {
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(actual[i], expected[i], tolerance) << "channel " << i;
  }
}

TEST(Kinematics, StandingPoseIsZeroEverywhere) {
  expect_angles(sagittal_flexion_deg(pose(0, 0, 0, 0)), {0, 0, 0, 0});
}

TEST(Kinematics, ArmRaisedForwardIsShoulderFlexion) {
  expect_angles(sagittal_flexion_deg(pose(30, 0, 0, 0)), {30, 0, 0, 0});
}

TEST(Kinematics, ArmBehindTheTrunkIsShoulderExtension) {
  expect_angles(sagittal_flexion_deg(pose(-25, 0, 0, 0)), {-25, 0, 0, 0});
}

TEST(Kinematics, ForearmForwardIsElbowFlexion) {
  expect_angles(sagittal_flexion_deg(pose(0, 90, 0, 0)), {0, 90, 0, 0});
}

TEST(Kinematics, ThighForwardShankVerticalIsHipAndKneeFlexion) {
  SkeletonPoints p = pose(0, 0, 0, 0);
  p.leg_knee = p.leg_hip + 40.0 * sagittal_direction(20.0);
  p.leg_ankle = p.leg_knee + 40.0 * sagittal_direction(0.0);
  expect_angles(sagittal_flexion_deg(p), {0, 0, 20, 20});
}

TEST(Kinematics, ThighBehindIsHipExtension) {
  expect_angles(sagittal_flexion_deg(pose(0, 0, -15, 0)), {0, 0, -15, 0});
}

TEST(Kinematics, RoundTripsPlantedAngles) {
  for (double shoulder : {-50.0, -10.0, 0.0, 35.0, 80.0}) {
    for (double elbow : {0.0, 20.0, 90.0, 130.0}) {
      for (double hip : {-20.0, 0.0, 15.0, 40.0}) {
        for (double knee : {0.0, 5.0, 60.0, 110.0}) {
          expect_angles(sagittal_flexion_deg(pose(shoulder, elbow, hip, knee)), {shoulder, elbow, hip, knee},
                        1e-9);
        }
      }
    }
  }
}

TEST(Kinematics, AnglesAreRelativeToTheTrunk) {
  // Trunk leaning 10 degrees forward over a vertical thigh: the hip is flexed by the lean.
  SkeletonPoints p = pose(0, 0, 0, 0);
  p.thorax = p.pelvis + 50.0 * Eigen::Vector3d(0.0, std::cos(rad(10)), std::sin(rad(10)));
  const std::array<double, 4> a = sagittal_flexion_deg(p);
  EXPECT_NEAR(a[2], 10.0, kTolDeg);
  EXPECT_NEAR(a[3], 0.0, kTolDeg);
}

TEST(Kinematics, OutOfPlaneComponentsAreProjectedAway) {
  // Abducting the arm sideways keeps its sagittal projection, hence its flexion angle.
  SkeletonPoints p = pose(30, 0, 0, 0);
  p.arm_elbow += Eigen::Vector3d(-12.0, 0.0, 0.0);
  p.arm_wrist += Eigen::Vector3d(-12.0, 0.0, 0.0);
  expect_angles(sagittal_flexion_deg(p), {30, 0, 0, 0});
}

TEST(Kinematics, InvariantToGlobalRotationTranslationAndScale) {
  const SkeletonPoints base = pose(25, 40, 18, 35);
  const std::array<double, 4> expected = sagittal_flexion_deg(base);
  std::vector<Eigen::Affine3d> transforms;
  for (double scale : {0.01, 1.0, 1000.0}) {
    Eigen::Affine3d t = Eigen::Affine3d::Identity();
    t.translate(Eigen::Vector3d(-543.3, 12.0, 1e3));
    t.rotate(Eigen::AngleAxisd(rad(73), Eigen::Vector3d(0.3, -1.0, 0.5).normalized()));
    t.scale(scale);
    transforms.push_back(t);
  }
  for (const Eigen::Affine3d& t : transforms)
    expect_angles(sagittal_flexion_deg(transformed(base, t)), expected, 1e-8);
}

TEST(Kinematics, InvariantToWhichGlobalAxisIsUp) {
  const SkeletonPoints y_up = pose(-20, 60, 30, 45);
  const std::array<double, 4> expected = {-20, 60, 30, 45};
  // Z up (Vicon, C3D): rotate +90 degrees about x. X up (Bandai bone frames): rotate -90 about z.
  Eigen::Affine3d z_up(Eigen::AngleAxisd(rad(90), Eigen::Vector3d::UnitX()));
  Eigen::Affine3d x_up(Eigen::AngleAxisd(rad(-90), Eigen::Vector3d::UnitZ()));
  Eigen::Affine3d facing_back(Eigen::AngleAxisd(rad(180), Eigen::Vector3d::UnitY()));
  for (const Eigen::Affine3d& t : {z_up, x_up, facing_back}) {
    expect_angles(sagittal_flexion_deg(transformed(y_up, t)), expected, 1e-9);
  }
}

TEST(Kinematics, LargeFlexionWrapsInsteadOfJumping) {
  // Shoulder at 170 and forearm past straight up: the elbow difference crosses +-180 and must be wrapped.
  const std::array<double, 4> a = sagittal_flexion_deg(pose(170, 30, 0, 0));
  EXPECT_NEAR(a[0], 170.0, kTolDeg);
  EXPECT_NEAR(a[1], 30.0, kTolDeg);
}

TEST(Kinematics, CoincidentHipsGiveNaNEverywhere) {
  SkeletonPoints p = pose(10, 10, 10, 10);
  p.right_hip = p.left_hip;
  for (double a : sagittal_flexion_deg(p)) EXPECT_TRUE(std::isnan(a));
}

TEST(Kinematics, TrunkAlongHipLineGivesNaNEverywhere) {
  SkeletonPoints p = pose(10, 10, 10, 10);
  p.thorax = p.pelvis + (p.left_hip - p.right_hip);
  for (double a : sagittal_flexion_deg(p)) EXPECT_TRUE(std::isnan(a));
}

TEST(Kinematics, CoincidentShoulderAndElbowGiveNaNForTheArmOnly) {
  SkeletonPoints p = pose(10, 20, 30, 40);
  p.arm_elbow = p.arm_shoulder;
  const std::array<double, 4> a = sagittal_flexion_deg(p);
  EXPECT_TRUE(std::isnan(a[0]));
  EXPECT_TRUE(std::isnan(a[1]));
  EXPECT_NEAR(a[2], 30.0, kTolDeg);
  EXPECT_NEAR(a[3], 40.0, kTolDeg);
}

TEST(Kinematics, CoincidentKneeAndAnkleGiveNaNForTheKneeOnly) {
  SkeletonPoints p = pose(10, 20, 30, 40);
  p.leg_ankle = p.leg_knee;
  const std::array<double, 4> a = sagittal_flexion_deg(p);
  EXPECT_NEAR(a[0], 10.0, kTolDeg);
  EXPECT_NEAR(a[1], 20.0, kTolDeg);
  EXPECT_NEAR(a[2], 30.0, kTolDeg);
  EXPECT_TRUE(std::isnan(a[3]));
}

TEST(Kinematics, SegmentPointingStraightSidewaysGivesNaN) {
  SkeletonPoints p = pose(0, 0, 0, 0);
  p.arm_elbow = p.arm_shoulder + Eigen::Vector3d(-30.0, 0.0, 0.0);
  const std::array<double, 4> a = sagittal_flexion_deg(p);
  EXPECT_TRUE(std::isnan(a[0]));
  EXPECT_TRUE(std::isnan(a[1]));
}

TEST(Kinematics, NaNInputGivesNaNNotGarbage) {
  SkeletonPoints p = pose(10, 20, 30, 40);
  p.leg_knee.x() = std::nan("");
  const std::array<double, 4> a = sagittal_flexion_deg(p);
  EXPECT_NEAR(a[0], 10.0, kTolDeg);
  EXPECT_TRUE(std::isnan(a[2]));
  EXPECT_TRUE(std::isnan(a[3]));

  SkeletonPoints q = pose(10, 20, 30, 40);
  q.pelvis.y() = std::nan("");
  for (double angle : sagittal_flexion_deg(q)) EXPECT_TRUE(std::isnan(angle));
}

}  // namespace
}  // namespace rehab
