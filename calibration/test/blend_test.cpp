#include "rehab/calibration/blend.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "../../core/test/synthetic.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/model_yaml.hpp"

namespace rehab::calibration {
namespace {

// A blend of `prior` at self weight `w` (what calibrate_blended would record, without the choice).
ModelBlend mix(double w, std::shared_ptr<const Model> prior) {
  ModelBlend b;
  b.self_weight = w;
  b.prior = std::move(prior);
  return b;
}

// Walks of the planted gait (core/test/synthetic.hpp), `cycles` each, leg offsets added to every sample and,
// with `noisy_deg`, offsets that nothing in the arm predicts: one per trial, +noisy_deg and -noisy_deg in
// turn (the markers or sensors sit a little differently each time), and a random one per cycle and joint,
// half as large. A fit of few such cycles learns partly that noise.
std::vector<Trial> walks(int count, int cycles, double noise_deg, Side side, double hip_shift = 0.0,
                         double knee_shift = 0.0, unsigned seed0 = 0, double noisy_deg = 0.0) {
  std::vector<Trial> trials;
  for (int s = 0; s < count; ++s) {
    test::SyntheticGait g;
    g.seed = seed0 + static_cast<unsigned>(s);
    g.noise_deg = noise_deg;
    for (int c = 0; c < cycles; ++c) {
      g.periods_s.push_back(1.0 + 0.05 * ((c * 7 + s) % 5 - 2));
      g.shoulder_amp_per_cycle.push_back(14.0 + ((c * 3 + s * 5) % 11));
    }
    Trial t = test::make_trial(g);
    for (double& v : t.angle(Channel::kHip)) v += hip_shift;
    for (double& v : t.angle(Channel::kKnee)) v += knee_shift;
    std::mt19937 rng(1000 + g.seed);
    std::normal_distribution<double> unit(0.0, 1.0);
    const double trial_hip = s % 2 == 0 ? noisy_deg : -noisy_deg, trial_knee = trial_hip;
    double start = 0.0;
    for (double period : g.periods_s) {
      const double hip = trial_hip + 0.5 * noisy_deg * unit(rng);
      const double knee = trial_knee + 0.5 * noisy_deg * unit(rng);
      for (std::size_t i = 0; i < t.size(); ++i) {
        if (t.time_s[i] < start || t.time_s[i] >= start + period) continue;
        t.angle(Channel::kHip)[i] += hip;
        t.angle(Channel::kKnee)[i] += knee;
      }
      start += period;
    }
    t.name = "walk-" + std::to_string(seed0 + static_cast<unsigned>(s));
    t.side = side;
    trials.push_back(std::move(t));
  }
  return trials;
}

constexpr Side kDriven = Side::kRightArmLeftLeg;
constexpr Side kOther = Side::kLeftArmRightLeg;

std::shared_ptr<const Model> population(double hip_shift, double knee_shift) {
  return std::make_shared<const Model>(
      calibrate(walks(4, 15, 0.3, kDriven, hip_shift, knee_shift, 100), MethodParams{}).model);
}

// The prior is the walker's own gait and the self session is short and noisy: the held-out self fit is worse
// than the prior, and the weight stays near the prior.
TEST(CalibrateBlended, ARightPriorAndFewNoisySelfCyclesKeepTheWeightNearThePrior) {
  const auto prior = population(0.0, 0.0);
  const Result r = calibrate_blended(walks(2, 12, 0.3, kOther, 0.0, 0.0, 0, 6.0), prior, MethodParams{},
                                     MapperMode::kWholeCycle);
  ASSERT_TRUE(r.model.blend.has_value());
  const ModelBlend& b = *r.model.blend;
  EXPECT_EQ(r.model.side, kDriven);
  EXPECT_EQ(b.folds, "trials");
  EXPECT_EQ(b.fold_count, 2);
  EXPECT_LE(b.self_weight, 0.3);
  EXPECT_LT(b.cv_prior_deg, b.cv_self_deg);
  EXPECT_LE(b.cv_blend_deg, b.cv_prior_deg);
  EXPECT_EQ(b.prior, prior);
}

// The prior is another walker's (legs offset by 8 and 12 deg) and the self session is clean: self wins.
TEST(CalibrateBlended, AWrongPriorGivesTheWeightToSelf) {
  const Result r = calibrate_blended(walks(1, 40, 0.3, kOther), population(8.0, 12.0), MethodParams{},
                                     MapperMode::kWholeCycle);
  ASSERT_TRUE(r.model.blend.has_value());
  const ModelBlend& b = *r.model.blend;
  EXPECT_EQ(b.folds, "cycles");  // one trial: cut into pieces of cycles
  EXPECT_EQ(b.fold_count, 5);
  EXPECT_GE(b.self_weight, 0.8);
  EXPECT_LT(b.cv_self_deg, b.cv_prior_deg);
  EXPECT_LE(b.cv_blend_deg, b.cv_self_deg);
}

// The played curve of a blend is the weighted sum of the two models' curves for the same arm cycle.
TEST(CalibrateBlended, TheBlendPlaysTheWeightedSumOfBothCurves) {
  const auto prior = population(8.0, 12.0);
  Model self = calibrate_mirrored(walks(2, 15, 0.3, kOther), MethodParams{}).model;
  const Trial played = walks(1, 10, 0.3, kDriven, 0.0, 0.0, 50).front();
  const TrialRun alone = run_online(std::make_shared<const Model>(self), MapperMode::kWholeCycle, played);
  auto prior_with_self_timing = std::make_shared<Model>(self);
  prior_with_self_timing->blend = mix(0.0, prior);
  self.blend = mix(0.25, prior);
  const TrialRun blended = run_online(std::make_shared<const Model>(self), MapperMode::kWholeCycle, played);
  const TrialRun from_prior = run_online(prior_with_self_timing, MapperMode::kWholeCycle, played);
  ASSERT_EQ(alone.setpoints.size(), blended.setpoints.size());
  std::size_t compared = 0;
  for (std::size_t i = 0; i < alone.setpoints.size(); ++i) {
    if (!alone.setpoints[i].valid) continue;
    ASSERT_TRUE(blended.setpoints[i].valid && from_prior.setpoints[i].valid);
    EXPECT_NEAR(blended.setpoints[i].knee_deg,
                0.25 * alone.setpoints[i].knee_deg + 0.75 * from_prior.setpoints[i].knee_deg, 1e-6);
    ++compared;
  }
  EXPECT_GT(compared, 500u);
}

// The self session's quality figure is the held-out self error of the blend's own folds (its weight-1
// score), per joint; it grows with what the arm does not predict.
TEST(CrossValidateSelf, IsTheBlendsHeldOutSelfErrorPerJoint) {
  const std::vector<Trial> session = walks(2, 12, 0.3, kOther, 0.0, 0.0, 0, 6.0);
  const SelfCrossValidation cv = cross_validate_self(session, MethodParams{}, MapperMode::kWholeCycle);
  const Result r = calibrate_blended(session, population(0.0, 0.0), MethodParams{}, MapperMode::kWholeCycle);
  EXPECT_EQ(cv.folds, "trials");
  EXPECT_EQ(cv.fold_count, 2);
  EXPECT_EQ(cv.folds_unfitted, 0);
  EXPECT_GT(cv.cycles_scored, 10);
  EXPECT_NEAR(0.5 * (cv.hip_concurrent_rmse_deg + cv.knee_concurrent_rmse_deg), r.model.blend->cv_self_deg,
              1e-9);
  const SelfCrossValidation clean =
      cross_validate_self(walks(1, 40, 0.3, kOther), MethodParams{}, MapperMode::kWholeCycle);
  EXPECT_EQ(clean.folds, "cycles");
  EXPECT_EQ(clean.fold_count, 5);
  EXPECT_LT(clean.hip_concurrent_rmse_deg, cv.hip_concurrent_rmse_deg);
  EXPECT_LT(clean.knee_concurrent_rmse_deg, cv.knee_concurrent_rmse_deg);
}

// Too few cycles for any fold's training part: nothing scored, NaN, every fold named.
TEST(CrossValidateSelf, FoldsTooSmallToCalibrateAreCountedAndGiveNaN) {
  const SelfCrossValidation cv =
      cross_validate_self(walks(2, 2, 0.3, kOther), MethodParams{}, MapperMode::kWholeCycle);
  EXPECT_EQ(cv.fold_count, 2);
  EXPECT_EQ(cv.folds_unfitted, 2);
  EXPECT_EQ(cv.warnings.size(), 2u);
  EXPECT_TRUE(std::isnan(cv.hip_concurrent_rmse_deg));
  EXPECT_TRUE(std::isnan(cv.knee_concurrent_rmse_deg));
  EXPECT_THROW(cross_validate_self({}, MethodParams{}, MapperMode::kWholeCycle), InputError);
}

TEST(CalibrateBlended, ThePriorForAnotherSideOrABlendIsAnError) {
  const auto other_side = std::make_shared<const Model>(
      calibrate(walks(3, 15, 0.3, kOther, 0.0, 0.0, 100), MethodParams{}).model);
  try {
    calibrate_blended(walks(2, 12, 0.3, kOther), other_side, MethodParams{}, MapperMode::kWholeCycle);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the prior is a model for left-arm-right-leg"), std::string::npos)
        << e.what();
  }
  const Result blend =
      calibrate_blended(walks(2, 12, 0.3, kOther), population(0, 0), MethodParams{}, MapperMode::kWholeCycle);
  EXPECT_THROW(calibrate_blended(walks(2, 12, 0.3, kOther), std::make_shared<const Model>(blend.model),
                                 MethodParams{}, MapperMode::kWholeCycle),
               InputError);
  // Folds too small to calibrate are left out and named; with none left the prior alone is kept.
  const Result few =
      calibrate_blended(walks(2, 7, 0.3, kOther), population(8, 12), MethodParams{}, MapperMode::kWholeCycle);
  ASSERT_TRUE(few.model.blend.has_value());
  EXPECT_EQ(few.model.blend->folds_unfitted, 2);
  EXPECT_EQ(few.model.blend->self_weight, 0.0);
  EXPECT_TRUE(std::isnan(few.model.blend->cv_blend_deg));
  const auto warned = [&](const std::string& text) {
    return std::count_if(few.warnings.begin(), few.warnings.end(),
                         [&](const std::string& w) { return w.find(text) != std::string::npos; });
  };
  EXPECT_EQ(warned("fold with trial 'walk-0' held out left out"), 1);
  EXPECT_EQ(warned("fold with trial 'walk-1' held out left out"), 1);
  EXPECT_EQ(warned("the self weight stays 0, the prior alone"), 1);
}

TEST(CalibrateBlended, TheModelFileRoundTripsWithItsPrior) {
  Result r = calibrate_blended(walks(2, 12, 0.3, kOther), population(8, 12), MethodParams{},
                               MapperMode::kWholeCycle);
  r.model.blend->prior_path = "population.yaml";
  r.model.blend->prior_sha256 = std::string(64, 'a');
  const std::string text = io::model_to_yaml(r.model);
  const Model back = io::model_from_yaml(text, "blend.yaml");
  ASSERT_TRUE(back.blend.has_value());
  EXPECT_EQ(back.blend->self_weight, r.model.blend->self_weight);
  EXPECT_EQ(back.blend->prior_sha256, std::string(64, 'a'));
  EXPECT_EQ(back.blend->prior_path, "population.yaml");
  EXPECT_EQ(back.blend->folds, "trials");
  EXPECT_EQ(back.blend->cv_blend_deg, r.model.blend->cv_blend_deg);
  EXPECT_EQ(back.blend->prior->whole_cycle.weights, r.model.blend->prior->whole_cycle.weights);
  EXPECT_EQ(back.blend->prior->mean_curve.knee.coefficients(),
            r.model.blend->prior->mean_curve.knee.coefficients());
  EXPECT_EQ(io::model_to_yaml(back), text);  // exactly
  // A model file without a blend (every file from before it) still loads, as the model alone.
  EXPECT_FALSE(io::model_from_yaml(io::model_to_yaml(*r.model.blend->prior), "old.yaml").blend.has_value());
  // A broken prior inside the file is named with its field.
  std::string broken = text;
  broken.replace(broken.find("    format:"), 11, "    formet:");
  try {
    io::model_from_yaml(broken, "blend.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("blend.yaml: blend.prior_model"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rehab::calibration
