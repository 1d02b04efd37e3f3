// The unlike-walker guard: the whole-cycle curve shrunk toward the baseline (the mean calibration curve) by a
// weight that grows with the arm cycle's distance from the calibration inputs, so that on a walker unlike
// every calibration walker the mode degrades to the baseline instead of falling below it. The weight's shape
// (a floor and a ramp) is chosen by cross-validation over the calibration cycles only: held out by trial
// (a walker like the calibration), by walker (a name apart from its take number: a style, a subject) and,
// when calibration holds two sources or more, by source (a lab or data set), pooled, so the ramp learns how
// much to trust the map at each distance.
//
//   BaselineGuard g =
//       rehab::fit_baseline_guard(U, Y, trial_of_row, walker_of_row, {5, 4, 16, true}, source_of_row);
//   double w = rehab::guard_weight(g, map, u);   // 0: the map alone, 1: the baseline
//   Eigen::VectorXd played = (1 - w) * map.predict(u) + w * map.output_mean;
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "rehab/core/whole_cycle.hpp"

namespace rehab {

// How far an arm cycle lies from calibration, as the guard's ramp reads it (both exclude the duration: pace
// is allowed to change).
enum class GuardDistance {
  kFromCentre = 0,   // WholeCycleMap::distance over the largest calibration one: 1 = the edge of the inputs
  kFromNearest = 1,  // RMS per input of the standardised distance to the nearest calibration cycle
};

struct BaselineGuard {
  double floor = 0.0;  // shrink at every distance, in [0, 1]
  GuardDistance distance = GuardDistance::kFromCentre;
  double start = 0.0;            // distance where the ramp begins (see guard_distance)
  double span = 0.0;             // distance over which the ramp rises by 1; 0 = no ramp
  double cv_rmse_deg = 0.0;      // pooled cross-validated leg-curve RMSE with this guard
  double cv_rmse_off_deg = 0.0;  // the same cycles without it (floor 0, no ramp)

  // clamp(floor + max(0, ratio - start) / span, 0, 1); the floor alone when span is 0.
  double weight(double ratio) const;
  bool off() const { return floor == 0.0 && span == 0.0; }
};

// The arm cycle's distance from calibration in the given measure. kFromNearest needs stored calibration
// cycles (WholeCycleMap::has_neighbours); without them it is 0.
double guard_distance(const WholeCycleMap& map, const Eigen::VectorXd& inputs, GuardDistance measure);

// The shrink weight the guard gives this arm cycle.
double guard_weight(const BaselineGuard& guard, const WholeCycleMap& map, const Eigen::VectorXd& inputs);

// One held-out cycle of the guard's cross-validation, as the three products that give its error at any
// weight w: |A - w D|^2 = aa - 2 w ad + w^2 dd, with A = target - played and D = baseline - played (Parseval
// weighted, so aa is the curve's mean-square error in deg^2).
struct GuardSample {
  double from_centre = 0.0, from_nearest = 0.0;  // guard_distance in each measure
  double aa = 0.0, ad = 0.0, dd = 0.0;
  double weight = 1.0;  // the held-out cycles it stands for (a large fold scores an even sample of them)
};

// The guard of least pooled (weighted) squared error over a fixed grid (floor 0, 0.1, ..., 1; either distance
// measure; ramp start and span from a short list, or none). Ties keep the least shrink: with no sample, or
// where shrinking never helps, off.
BaselineGuard choose_baseline_guard(const std::vector<GuardSample>& samples);

// How each cross-validation fold refits the whole-cycle map: fit_whole_cycle's arguments, in the input
// form calibration chose.
struct GuardFit {
  int folds = 5;
  int arm_order = 4;
  int max_neighbours = 16;
  bool neighbour_fallback = true;  // an unusual cycle plays its nearest cycles (else the mean curve)
};

// Above this many cycles a calibration is large: the guard's cross-validation is then bounded in cost
// (n log n in the cycles), as the whole-cycle map's own is. In each fold the map is refitted at `choice`
// (the whole map's hyper-parameters: choice_of the map calibration fitted on every row; when absent, the
// guard fits that map itself) without a cross-validation of its own (a choice made on a thousand cycles or
// more barely moves when a fold is held out), the scored held-out cycles are an even sample (every s-th of
// each fold in row order, the same s in every fold, each standing for its fold's share) of at most about
// kGuardMaxScoredPerPartition per partition, and the walker and source partitions have at most
// kGuardMaxFoldsPerKind folds (walkers, or sources, in order of first appearance, round robin: each is still
// held out once, with the others of its fold). A small calibration is cross-validated in full.
constexpr long kGuardLargeCalibration = 1000;
constexpr long kGuardMaxScoredPerPartition = 2000;
constexpr int kGuardMaxFoldsPerKind = 10;

// Held-out samples for one partition: `fold_of[i]` names the fold of row i; each fold is held out in turn,
// the map refitted on the rest by fit_whole_cycle (its own cross-validation over the training rows' trials,
// `trial_of_row`), and each held-out cycle scored as the mode plays it (an unusual cycle: its nearest
// cycles or the mean, as `fit.neighbour_fallback` says). Folds that leave fewer than 4 training rows are
// skipped. With more than kGuardLargeCalibration rows, bounded as that constant says: refits at `choice`
// (when absent, the choice of fit_whole_cycle on every row), scored cycles capped; the folds are the
// caller's.
std::vector<GuardSample> guard_samples(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                                       const std::vector<int>& trial_of_row, const std::vector<int>& fold_of,
                                       const GuardFit& fit,
                                       const std::optional<WholeCycleChoice>& choice = std::nullopt);

// Pools guard_samples over the partitions by trial (`fit.folds` folds, as fit_whole_cycle makes them),
// leave-one-walker-out and, when `source_of_row` names two sources or more, leave-one-source-out, and
// chooses the guard on them. A source fold is the only one that shows the map a lab it has never seen (its
// offsets, its marker set, its population), an error no walker fold of one source can show. With fewer
// than two walkers and fewer than two sources: no guard (off). An empty `source_of_row`: no source folds.
// A large calibration (kGuardLargeCalibration) has at most kGuardMaxFoldsPerKind walker and source folds.
BaselineGuard fit_baseline_guard(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                                 const std::vector<int>& trial_of_row, const std::vector<int>& walker_of_row,
                                 const GuardFit& fit, const std::vector<int>& source_of_row = {},
                                 const std::optional<WholeCycleChoice>& choice = std::nullopt);

// A trial's walker: its file name without directory and extension, and without its last run of digits and
// what follows (a take number): "dataset-2_walk_normal_003.bvh" -> "dataset-2_walk_normal_",
// "Straight/HC033A10.csv" -> "HC033A", "35_01.amc" -> "35_"; a name without digits is its own walker.
std::string walker_key(const std::string& trial_name);

}  // namespace rehab
