// The unlike-walker guard: its weight as a pure function, its choice on planted held-out errors, and its
// cross-validated fit on planted walkers, off where every walker follows one relation and on where each
// walker follows its own.
#include "rehab/core/baseline_guard.hpp"

#include <gtest/gtest.h>

#include <random>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

TEST(BaselineGuard, WeightIsTheFloorPlusAClampedRamp) {
  BaselineGuard g;
  EXPECT_TRUE(g.off());
  EXPECT_EQ(g.weight(10.0), 0.0);
  g.floor = 0.2;
  EXPECT_EQ(g.weight(0.0), 0.2);
  EXPECT_EQ(g.weight(10.0), 0.2);  // no ramp: the floor everywhere
  g.start = 1.0;
  g.span = 2.0;
  EXPECT_FALSE(g.off());
  EXPECT_EQ(g.weight(0.5), 0.2);                 // before the ramp
  EXPECT_NEAR(g.weight(2.0), 0.2 + 0.5, 1e-12);  // half way up
  EXPECT_EQ(g.weight(5.0), 1.0);                 // clamped: the baseline alone
  g.floor = 0.0;
  EXPECT_FALSE(g.off());  // a ramp alone is a guard
  EXPECT_EQ(g.weight(1.0), 0.0);
}

// Near cycles (distance 0.5) where the map is exact, far ones (distance 3) where the baseline is.
std::vector<GuardSample> near_exact_far_baseline(int near, int far) {
  std::vector<GuardSample> s;
  for (int i = 0; i < near; ++i) s.push_back({0.5, 0.5, 0.0, 0.0, 4.0});  // A = 0, |D|^2 = 4
  for (int i = 0; i < far; ++i) s.push_back({3.0, 3.0, 9.0, 9.0, 9.0});   // A = D: w = 1 is exact
  return s;
}

TEST(BaselineGuard, ChoiceShrinksFarCyclesOnlyWhereTheBaselineIsBetter) {
  EXPECT_TRUE(choose_baseline_guard({}).off());
  EXPECT_TRUE(choose_baseline_guard(near_exact_far_baseline(20, 0)).off());  // shrinking never helps
  const BaselineGuard g = choose_baseline_guard(near_exact_far_baseline(20, 10));
  EXPECT_EQ(g.weight(0.5), 0.0);
  EXPECT_EQ(g.weight(3.0), 1.0);
  EXPECT_NEAR(g.cv_rmse_deg, 0.0, 1e-12);
  EXPECT_NEAR(g.cv_rmse_off_deg, std::sqrt(90.0 / 30.0), 1e-12);
  // Where the map is as wrong everywhere and the baseline halves the error at every distance: a floor.
  std::vector<GuardSample> everywhere;
  for (int i = 0; i < 30; ++i) everywhere.push_back({0.1 * i, 0.1 * i, 4.0, 2.0, 1.0});  // best w = 1
  const BaselineGuard flat = choose_baseline_guard(everywhere);
  EXPECT_EQ(flat.weight(0.0), 1.0);
}

// Walkers: each has its own region of the arm inputs (offset `spread` x a random direction) and, when
// `own_relation`, its own leg offset unrelated to where its arm lies; otherwise one linear relation for all.
struct Walkers {
  Eigen::MatrixXd inputs, targets;
  std::vector<int> trial, walker;
};

const GuardFit kFit{5, 4, 16, true};

Walkers planted_walkers(bool own_relation, unsigned seed, int walkers = 8, int cycles_per = 8) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const int trials_per = 3, rows = walkers * trials_per * cycles_per;
  Walkers d{Eigen::MatrixXd(rows, 5), Eigen::MatrixXd(rows, 6), {}, {}};
  int r = 0;
  for (int w = 0; w < walkers; ++w) {
    Eigen::VectorXd centre(4), offset(6);
    for (int c = 0; c < 4; ++c) centre[c] = 2.0 * n(rng);
    for (int c = 0; c < 6; ++c) offset[c] = 5.0 * n(rng);
    for (int t = 0; t < trials_per; ++t)
      for (int k = 0; k < cycles_per; ++k, ++r) {
        for (int c = 0; c < 4; ++c) d.inputs(r, c) = centre[c] + 0.3 * n(rng);
        d.inputs(r, 4) = 1.0 + 0.05 * n(rng);
        const Eigen::VectorXd x = d.inputs.row(r).head(4).transpose();
        Eigen::VectorXd y(6);
        y << 3.0 * x[0] - x[1], 2.0 * x[2], x[3] + x[0], -x[1], 4.0 * x[3], x[2] - x[0];
        if (own_relation) y = 0.2 * y + offset;
        for (int c = 0; c < 6; ++c) d.targets(r, c) = y[c] + 0.05 * n(rng);
        d.trial.push_back(w * trials_per + t);
        d.walker.push_back(w);
      }
  }
  return d;
}

TEST(BaselineGuard, FitIsOffWhereEveryWalkerFollowsOneRelation) {
  const Walkers d = planted_walkers(false, 11);
  const WholeCycleMap map = fit_whole_cycle(d.inputs, d.targets, d.trial, 5, 4, 16);
  const BaselineGuard g = fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit);
  for (Eigen::Index i = 0; i < d.inputs.rows(); i += 7)
    EXPECT_LE(guard_weight(g, map, d.inputs.row(i).transpose()), 0.1) << i;
  EXPECT_LE(g.cv_rmse_deg, g.cv_rmse_off_deg);
}

TEST(BaselineGuard, FitShrinksAWalkerUnlikeTheCalibrationWhenEachFollowsItsOwn) {
  const Walkers d = planted_walkers(true, 12);
  const WholeCycleMap map = fit_whole_cycle(d.inputs, d.targets, d.trial, 5, 4, 16);
  const BaselineGuard g = fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit);
  EXPECT_FALSE(g.off());
  EXPECT_LT(g.cv_rmse_deg, 0.97 * g.cv_rmse_off_deg);
  // A new walker, far from every calibration one, gets most of the baseline; a calibration cycle little.
  Eigen::VectorXd stranger(5);
  stranger << 6.0, -6.0, 6.0, -6.0, 1.0;
  EXPECT_GE(guard_weight(g, map, stranger), 0.5);
  EXPECT_LT(guard_weight(g, map, d.inputs.row(0).transpose()), guard_weight(g, map, stranger));
  // One walker: the cross-validation cannot hold out a new one, so no guard.
  EXPECT_TRUE(
      fit_baseline_guard(d.inputs, d.targets, d.trial, std::vector<int>(d.trial.size(), 0), kFit).off());
  // Trial folds alone hold out cycles of walkers the map has seen: far smaller errors than a new walker's.
  const std::vector<GuardSample> by_trial = guard_samples(d.inputs, d.targets, d.trial, d.trial, kFit);
  const std::vector<GuardSample> by_walker = guard_samples(d.inputs, d.targets, d.trial, d.walker, kFit);
  const auto mean_aa = [](const std::vector<GuardSample>& s) {
    double sum = 0.0;
    for (const GuardSample& x : s) sum += x.aa;
    return sum / static_cast<double>(s.size());
  };
  ASSERT_EQ(by_trial.size(), by_walker.size());
  EXPECT_LT(mean_aa(by_trial), 0.5 * mean_aa(by_walker));
}

// Sources (labs): each has its own region of the arm inputs and its own leg offset, which every walker of
// that source shares and which its arm does not show; within a source the walkers follow one relation.
// Trial and walker folds then always train on the held-out cycle's own source and see small errors; only
// a source fold shows the map a lab it has never seen.
struct Sources {
  Walkers d;
  std::vector<int> source;
};

Sources planted_sources(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const int sources = 4, walkers_per = 3, trials_per = 2, cycles_per = 8;
  const int rows = sources * walkers_per * trials_per * cycles_per;
  Sources s{{Eigen::MatrixXd(rows, 5), Eigen::MatrixXd(rows, 6), {}, {}}, {}};
  int r = 0;
  for (int src = 0; src < sources; ++src) {
    Eigen::VectorXd lab_centre(4), lab_offset(6);
    for (int c = 0; c < 4; ++c) lab_centre[c] = 3.0 * n(rng);
    for (int c = 0; c < 6; ++c) lab_offset[c] = 6.0 * n(rng);
    for (int w = 0; w < walkers_per; ++w) {
      Eigen::VectorXd centre = lab_centre;
      for (int c = 0; c < 4; ++c) centre[c] += 0.4 * n(rng);
      for (int t = 0; t < trials_per; ++t)
        for (int k = 0; k < cycles_per; ++k, ++r) {
          for (int c = 0; c < 4; ++c) s.d.inputs(r, c) = centre[c] + 0.3 * n(rng);
          s.d.inputs(r, 4) = 1.0 + 0.05 * n(rng);
          const Eigen::VectorXd x = s.d.inputs.row(r).head(4).transpose();
          Eigen::VectorXd y(6);
          y << x[0] - x[1], x[2], x[3] + x[0], -x[1], x[3], x[2] - x[0];
          y += lab_offset;
          for (int c = 0; c < 6; ++c) s.d.targets(r, c) = y[c] + 0.05 * n(rng);
          s.d.trial.push_back((src * walkers_per + w) * trials_per + t);
          s.d.walker.push_back(src * walkers_per + w);
          s.source.push_back(src);
        }
    }
  }
  return s;
}

TEST(BaselineGuard, SourceFoldsShrinkANewLabWhereTrialAndWalkerFoldsSeeNoNeed) {
  const Sources s = planted_sources(21);
  const Walkers& d = s.d;
  const BaselineGuard without = fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit);
  const BaselineGuard with = fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit, s.source);
  // Inside each lab the map is near exact: trial and walker folds find little to gain by shrinking. A
  // held-out lab's error is far larger, and the baseline beats the map there: the guard gains much more.
  EXPECT_FALSE(with.off());
  const auto gain = [](const BaselineGuard& g) { return 1.0 - g.cv_rmse_deg / g.cv_rmse_off_deg; };
  EXPECT_LT(gain(without), 0.5 * gain(with));
  const std::vector<GuardSample> by_walker = guard_samples(d.inputs, d.targets, d.trial, d.walker, kFit);
  const std::vector<GuardSample> by_source = guard_samples(d.inputs, d.targets, d.trial, s.source, kFit);
  // The cycles of a held-out lab, as far out as they lie, get more of the baseline.
  const auto mean_weight = [&](const BaselineGuard& g) {
    double sum = 0.0;
    for (const GuardSample& x : by_source)
      sum += g.weight(g.distance == GuardDistance::kFromCentre ? x.from_centre : x.from_nearest);
    return sum / static_cast<double>(by_source.size());
  };
  EXPECT_GT(mean_weight(with), mean_weight(without) + 0.1);
  const auto mean_aa = [](const std::vector<GuardSample>& x) {
    double sum = 0.0;
    for (const GuardSample& g : x) sum += g.aa;
    return sum / static_cast<double>(x.size());
  };
  EXPECT_LT(4.0 * mean_aa(by_walker), mean_aa(by_source));
  // One source named for every cycle, or none at all: the walker folds' guard, unchanged.
  const BaselineGuard one =
      fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit, std::vector<int>(d.trial.size(), 0));
  EXPECT_EQ(one.floor, without.floor);
  EXPECT_EQ(one.span, without.span);
  EXPECT_EQ(one.cv_rmse_deg, without.cv_rmse_deg);
  // Two sources suffice even where every cycle has one walker key.
  EXPECT_FALSE(
      fit_baseline_guard(d.inputs, d.targets, d.trial, std::vector<int>(d.trial.size(), 0), kFit, s.source)
          .off());
}

// A large calibration (kGuardLargeCalibration): 14 walkers of 150 cycles, 2,100 in all.
TEST(BaselineGuard, LargeCalibrationScoresAnEvenSampleAndStillShrinksAnUnlikeWalker) {
  const Walkers d = planted_walkers(true, 12, 14, 50);
  const auto rows = static_cast<double>(d.inputs.rows());
  ASSERT_GT(d.inputs.rows(), kGuardMaxScoredPerPartition);
  const std::vector<GuardSample> by_walker = guard_samples(d.inputs, d.targets, d.trial, d.walker, kFit);
  // Every second held-out cycle of each of the 14 folds, each standing for its fold's share of the cycles.
  EXPECT_LE(by_walker.size(), static_cast<std::size_t>(kGuardMaxScoredPerPartition) + 14);
  EXPECT_GE(by_walker.size(), static_cast<std::size_t>(rows / 2));
  double cycles = 0.0;
  for (const GuardSample& x : by_walker) cycles += x.weight;
  EXPECT_NEAR(cycles, rows, 1e-9);
  const BaselineGuard g = fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit);
  EXPECT_FALSE(g.off());
  EXPECT_LT(g.cv_rmse_deg, 0.97 * g.cv_rmse_off_deg);
  // The refits' choice is the whole map's: given or fitted by the guard, the same guard.
  const BaselineGuard same =
      fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit, {},
                         choice_of(fit_whole_cycle(d.inputs, d.targets, d.trial, 5, 4, 16)));
  EXPECT_EQ(same.cv_rmse_deg, g.cv_rmse_deg);
  EXPECT_EQ(same.cv_rmse_off_deg, g.cv_rmse_off_deg);
  // At most kGuardMaxFoldsPerKind walker folds: the 14 walkers dealt round robin, as if walkers 10-13
  // were walkers 0-3.
  std::vector<int> dealt = d.walker;
  for (int& w : dealt) w %= kGuardMaxFoldsPerKind;
  const BaselineGuard grouped = fit_baseline_guard(d.inputs, d.targets, d.trial, dealt, kFit);
  EXPECT_EQ(grouped.cv_rmse_deg, g.cv_rmse_deg);
  EXPECT_EQ(grouped.floor, g.floor);
  EXPECT_EQ(grouped.span, g.span);
}

TEST(BaselineGuard, BadShapesAreErrors) {
  const Walkers d = planted_walkers(false, 13);
  EXPECT_THROW(fit_baseline_guard(d.inputs, d.targets, d.trial, {1, 2}, kFit), InputError);
  EXPECT_THROW(guard_samples(d.inputs, d.targets, d.trial, {0}, kFit), InputError);
  EXPECT_THROW(fit_baseline_guard(d.inputs, d.targets, d.trial, d.walker, kFit, {0, 1}), InputError);
}

TEST(WalkerKey, IsTheNameWithoutItsTakeNumber) {
  EXPECT_EQ(walker_key("data/bandai/dataset-2_walk_normal_003.bvh"), "dataset-2_walk_normal_");
  EXPECT_EQ(walker_key("Straight/HC033A10.csv"), "HC033A");
  EXPECT_EQ(walker_key("cmu/35_01.amc"), "35_");
  EXPECT_EQ(walker_key("PiG_Motion-FlatFoot-Full.c3d"), "PiG_Motion-FlatFoot-Full");
  EXPECT_EQ(walker_key("0042.csv"), "0042");  // nothing but a number: its own walker
  EXPECT_EQ(walker_key("a\\b\\walk7x.bvh"), "walk");
}

}  // namespace
}  // namespace rehab
