#include "rehab/calibration/calibrate.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include "../../core/test/synthetic.hpp"
#include "rehab/core/error.hpp"

namespace rehab::calibration {
namespace {

TEST(SelectRepresentatives, PrefersTheWellConditionedSubset) {
  // Clusters 0-3 are nearly parallel (condition in the thousands); 4 differs; the rule must take it.
  Eigen::MatrixXd leg(5, 4);
  leg << -4.0, 40.0, 60.0, 2.0,  //
      -4.1, 40.2, 60.1, 2.05,    //
      -3.9, 39.8, 60.3, 1.95,    //
      -4.0, 40.1, 59.8, 2.1,     //
      10.0, 30.0, 70.0, 15.0;
  double cond = 0.0;
  const auto chosen = select_representatives(leg, {10, 10, 10, 10, 10}, ReferenceParams{}, &cond);
  ASSERT_EQ(chosen.size(), 4u);
  EXPECT_EQ(chosen.back(), 4);
  Eigen::Matrix4d worst;
  for (int j = 0; j < 4; ++j) worst.col(j) = leg.row(j).transpose();
  const Eigen::Vector4d sv = Eigen::JacobiSVD<Eigen::Matrix4d>(worst).singularValues();
  EXPECT_LT(cond, sv[0] / sv[3]);
}

TEST(SelectRepresentatives, SmallClustersAreSkippedAndTooFewIsAnError) {
  Eigen::MatrixXd leg = Eigen::MatrixXd::Random(5, 4);
  const auto chosen = select_representatives(leg, {1, 5, 5, 5, 5}, ReferenceParams{}, nullptr);
  EXPECT_EQ(chosen, std::vector<int>({1, 2, 3, 4}));
  EXPECT_THROW(select_representatives(Eigen::MatrixXd::Random(3, 4), {5, 5, 5}, ReferenceParams{}, nullptr),
               InputError);
}

std::vector<Trial> synthetic_trials() {
  std::vector<Trial> trials;
  for (int s = 0; s < 4; ++s) {
    test::SyntheticGait g;
    g.seed = static_cast<unsigned>(s);
    g.noise_deg = 0.3;
    for (int c = 0; c < 15; ++c) {
      g.periods_s.push_back(1.0 + 0.05 * ((c * 7 + s) % 5 - 2));
      g.shoulder_amp_per_cycle.push_back(14.0 + ((c * 3 + s * 5) % 11));
    }
    trials.push_back(test::make_trial(g));
    trials.back().name = "synthetic-" + std::to_string(s);
  }
  return trials;
}

TEST(Calibrate, SyntheticGaitGivesAUsableModel) {
  const Result r = calibrate(synthetic_trials(), MethodParams{});
  const Model& m = r.model;
  EXPECT_GE(m.map.cycles, 40);
  // Hip amplitude was planted as 15 + 0.5 (shoulder amplitude - 20): the hip peak rises 0.5 deg per deg
  // of shoulder swing, i.e. +0.25 per deg of shoulder peak and -0.25 per deg of shoulder trough.
  EXPECT_NEAR(m.map.T(1, 1) - m.map.T(1, 0), 0.5, 0.1);
  EXPECT_EQ(m.representatives.size(), 4u);
  EXPECT_EQ(m.reference_curves.size(), 4u);
  EXPECT_NEAR(m.mean_cycle_s, 1.0, 0.03);
  EXPECT_NO_THROW(validate(m));
}

// The other pair's trials (left arm, right leg) give the model of the opposite side, with the coupling,
// the rate bounds and every other part learned from them unchanged: the same numbers as a calibration of the
// same angles labelled as the driven side.
TEST(CalibrateMirrored, LearnsFromTheOtherPairAndWritesTheModelForTheDrivenSide) {
  std::vector<Trial> other_pair = synthetic_trials();
  for (Trial& t : other_pair) t.side = Side::kLeftArmRightLeg;
  const Result mirrored = calibrate_mirrored(other_pair, MethodParams{});
  EXPECT_EQ(mirrored.model.side, Side::kRightArmLeftLeg);
  ASSERT_TRUE(mirrored.model.provenance.mirrored_from.has_value());
  EXPECT_EQ(*mirrored.model.provenance.mirrored_from, Side::kLeftArmRightLeg);
  const Result direct = calibrate(synthetic_trials(), MethodParams{});
  EXPECT_FALSE(direct.model.provenance.mirrored_from.has_value());
  EXPECT_EQ(mirrored.model.map.T, direct.model.map.T);
  EXPECT_NEAR(mirrored.model.map.T(1, 1) - mirrored.model.map.T(1, 0), 0.5, 0.1);  // the planted coupling
  EXPECT_EQ(mirrored.model.rate_bounds[2].upper_deg_s, direct.model.rate_bounds[2].upper_deg_s);
  EXPECT_EQ(mirrored.model.whole_cycle.weights, direct.model.whole_cycle.weights);
  EXPECT_EQ(mirrored.model.mean_curve.knee.coefficients(), direct.model.mean_curve.knee.coefficients());

  // And the other way round: a left-arm-right-leg rig learns from the right arm and the left leg.
  const Result left = calibrate_mirrored(synthetic_trials(), MethodParams{});
  EXPECT_EQ(left.model.side, Side::kLeftArmRightLeg);
  EXPECT_EQ(*left.model.provenance.mirrored_from, Side::kRightArmLeftLeg);

  other_pair[1].side = Side::kRightArmLeftLeg;  // one trial of the driven pair among them
  try {
    calibrate_mirrored(other_pair, MethodParams{});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic-1"), std::string::npos) << e.what();
  }
}

TEST(Calibrate, BadInputsAreErrorsNamingTheTrial) {
  auto trials = synthetic_trials();
  trials[2].side = Side::kLeftArmRightLeg;
  try {
    calibrate(trials, MethodParams{});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic-2"), std::string::npos) << e.what();
  }
  auto few = synthetic_trials();
  few.resize(1);
  few[0].time_s.resize(300);
  for (auto& ch : few[0].angles_deg) ch.resize(300);
  EXPECT_THROW(calibrate(few, MethodParams{}), InputError);
}

}  // namespace
}  // namespace rehab::calibration
