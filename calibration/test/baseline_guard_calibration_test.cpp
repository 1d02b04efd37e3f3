// The unlike-walker guard as calibration chooses it: from the calibration trials alone (their names give
// the walkers), off where the walkers' arm-to-leg relation is one, on where each walker's leg differs in a
// way its arm does not show; and the restored curve it then plays.
#include <gtest/gtest.h>

#include <string>

#include "../../core/test/synthetic.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/cycles.hpp"
#include "rehab/core/restoration.hpp"

namespace rehab::calibration {
namespace {

// Four walkers of three takes each ("walker<w>_00<t>"). Each walker swings the arm with its own amplitude
// range; with `own_legs`, each also carries its own hip and knee offset, unrelated to its arm (a style the
// arm does not show), else every walker's leg follows the arm the same way.
std::vector<Trial> walkers(bool own_legs) {
  const double arm_base[] = {12.0, 18.0, 24.0, 30.0};
  const double hip_offset[] = {9.0, -11.0, 12.0, -8.0}, knee_offset[] = {-10.0, 12.0, -9.0, 11.0};
  std::vector<Trial> trials;
  for (int w = 0; w < 4; ++w)
    for (int t = 0; t < 3; ++t) {
      test::SyntheticGait g;
      g.seed = static_cast<unsigned>(10 * w + t);
      g.noise_deg = 0.3;
      for (int c = 0; c < 12; ++c) {
        g.periods_s.push_back(1.0 + 0.04 * ((c * 7 + t) % 5 - 2));
        g.shoulder_amp_per_cycle.push_back(arm_base[w] + ((c * 3 + t * 5) % 5));
      }
      Trial trial = test::make_trial(g);
      if (own_legs) {
        for (double& v : trial.angle(Channel::kHip)) v += hip_offset[w];
        for (double& v : trial.angle(Channel::kKnee)) v += knee_offset[w];
      }
      trial.name = "data/walker" + std::to_string(w) + "_00" + std::to_string(t + 1) + ".csv";
      trials.push_back(std::move(trial));
    }
  return trials;
}

ArmCycle arm_cycle_of(const Trial& trial, const Model& model) {
  const std::vector<CycleRecord> cycles = extract_cycles(trial, model.params, model.rate_bounds, true);
  for (const CycleRecord& c : cycles)
    if (c.span.reject == CycleReject::kNone)
      return ArmCycle{c.arm.value, c.span.duration(), c.shoulder_curve, c.elbow_curve};
  ADD_FAILURE() << "no accepted cycle in " << trial.name;
  return {};
}

TEST(BaselineGuardCalibration, OffWhereEveryWalkerFollowsTheArmTheSameWay) {
  const Model m = calibrate(walkers(false), MethodParams{}).model;
  const ArmCycle arm = arm_cycle_of(walkers(false)[4], m);
  const RestoredCycle r = restore(m, MapperMode::kWholeCycle, arm);
  EXPECT_LE(r.baseline_shrink, 0.1) << "floor " << m.baseline_guard.floor << " span "
                                    << m.baseline_guard.span;
}

TEST(BaselineGuardCalibration, OnWhereEachWalkersLegDiffersUnseenByTheArm) {
  const std::vector<Trial> trials = walkers(true);
  const Model m = calibrate(trials, MethodParams{}).model;
  EXPECT_FALSE(m.baseline_guard.off());
  EXPECT_LT(m.baseline_guard.cv_rmse_deg, m.baseline_guard.cv_rmse_off_deg);
  // The played curve is then the convex combination the guard's weight says.
  const ArmCycle arm = arm_cycle_of(trials[4], m);
  const RestoredCycle guarded = restore(m, MapperMode::kWholeCycle, arm);
  EXPECT_GT(guarded.baseline_shrink, 0.0);
  MethodParams no_guard;
  no_guard.whole_cycle.baseline_guard = 0;
  Model unguarded = m;
  unguarded.baseline_guard = BaselineGuard{};
  const RestoredCycle plain = restore(unguarded, MapperMode::kWholeCycle, arm);
  EXPECT_EQ(plain.baseline_shrink, 0.0);
  const double w = guarded.baseline_shrink;
  for (double phase : {0.0, 0.3, 0.7}) {
    EXPECT_NEAR(guarded.curve.hip.evaluate(phase),
                (1 - w) * plain.curve.hip.evaluate(phase) + w * m.mean_curve.hip.evaluate(phase), 1e-9);
    EXPECT_NEAR(guarded.curve.knee.evaluate(phase),
                (1 - w) * plain.curve.knee.evaluate(phase) + w * m.mean_curve.knee.evaluate(phase), 1e-9);
  }
  // The baseline mode itself is never guarded, and whole_cycle.baseline_guard = 0 calibrates none.
  EXPECT_EQ(restore(m, MapperMode::kBaseline, arm).baseline_shrink, 0.0);
  EXPECT_TRUE(calibrate(trials, no_guard).model.baseline_guard.off());
}

// Only the calibration trials choose it: the same trials give the same guard whatever is evaluated later,
// and the guard of one half of the walkers is not the guard of all of them.
TEST(BaselineGuardCalibration, ChosenFromTheCalibrationTrialsOnly) {
  const std::vector<Trial> all = walkers(true);
  const BaselineGuard a = calibrate(all, MethodParams{}).model.baseline_guard;
  const BaselineGuard b = calibrate(all, MethodParams{}).model.baseline_guard;
  EXPECT_EQ(a.floor, b.floor);
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.span, b.span);
  EXPECT_EQ(a.cv_rmse_deg, b.cv_rmse_deg);
  const std::vector<Trial> like(walkers(false));
  std::vector<Trial> mixed(like.begin(), like.begin() + 6);  // walkers 0 and 1, alike
  const BaselineGuard half = calibrate(mixed, MethodParams{}).model.baseline_guard;
  EXPECT_NE(half.cv_rmse_off_deg, a.cv_rmse_off_deg);
}

// Three labs of two walkers (two takes each), each lab's files in its own folder (or all in one): each
// lab's walkers share a hip and knee offset their arms do not show (a lab's marker set, say), and each lab
// its own arm range.
std::vector<Trial> labs(bool one_folder) {
  const double arm_base[] = {12.0, 21.0, 30.0};
  const double hip_offset[] = {10.0, -12.0, 3.0}, knee_offset[] = {-11.0, 4.0, 12.0};
  std::vector<Trial> trials;
  for (int lab = 0; lab < 3; ++lab)
    for (int w = 0; w < 2; ++w)
      for (int t = 0; t < 2; ++t) {
        test::SyntheticGait g;
        g.seed = static_cast<unsigned>(100 * lab + 10 * w + t);
        g.noise_deg = 0.3;
        for (int c = 0; c < 12; ++c) {
          g.periods_s.push_back(1.0 + 0.04 * ((c * 7 + t) % 5 - 2));
          g.shoulder_amp_per_cycle.push_back(arm_base[lab] + 2.0 * w + ((c * 3 + t * 5) % 3));
        }
        Trial trial = test::make_trial(g);
        for (double& v : trial.angle(Channel::kHip)) v += hip_offset[lab];
        for (double& v : trial.angle(Channel::kKnee)) v += knee_offset[lab];
        trial.name = std::string("data/") + (one_folder ? "all" : "lab" + std::to_string(lab)) + "/walker" +
                     std::to_string(2 * lab + w) + "_00" + std::to_string(t + 1) + ".csv";
        trials.push_back(std::move(trial));
      }
  return trials;
}

// The source folds come from the trials' folders: three folders hold each lab out in turn, which shows the
// cross-validation what a new lab costs; one folder for all leaves only the trial and walker folds, inside
// which every held-out walker has a lab mate in calibration.
TEST(BaselineGuardCalibration, HoldsOutEachSourceWhenCalibrationHasSeveral) {
  const BaselineGuard by_source = calibrate(labs(false), MethodParams{}).model.baseline_guard;
  const BaselineGuard one_source = calibrate(labs(true), MethodParams{}).model.baseline_guard;
  EXPECT_FALSE(by_source.off());
  EXPECT_LT(by_source.cv_rmse_deg, by_source.cv_rmse_off_deg);
  // The new lab's cycles weigh in: the unguarded pooled error is larger than the trial and walker folds'.
  EXPECT_GT(by_source.cv_rmse_off_deg, one_source.cv_rmse_off_deg);
}

// A source is the first folder below the one every name shares, whatever the format and the depth.
TEST(SourceKeys, AreTheFirstFolderBelowTheSharedOne) {
  const auto keys_of = [](const std::vector<std::string>& names) {
    std::vector<Trial> trials(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) trials[i].name = names[i];
    return source_keys(trials);
  };
  using Keys = std::vector<std::string>;
  EXPECT_EQ(keys_of({"data/bandai/a_001.bvh", "data/zoo/Straight/HC1.csv", "data/zoo/raw/Straight/HC2.c3d",
                     "data/btk/PiG.c3d"}),
            (Keys{"bandai", "zoo", "zoo", "btk"}));
  EXPECT_EQ(keys_of({"data/zoo/Straight/HC1.csv", "data/zoo/Turn/HC2.csv"}), (Keys{"Straight", "Turn"}));
  EXPECT_EQ(keys_of({"/abs/one/a.bvh", "/abs/one/b.bvh"}), (Keys{"", ""}));  // one folder: one source
  EXPECT_EQ(keys_of({"a.bvh", "lab\\b.bvh"}), (Keys{"", "lab"}));
  EXPECT_TRUE(keys_of({}).empty());
}

}  // namespace
}  // namespace rehab::calibration
