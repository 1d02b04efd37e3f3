// The population/self blend (issue 15, docs/METHOD.md §11): a self (mirrored) calibration played mixed with
// a population prior, the mixing weight chosen by cross-validation over the self session itself.
//
//   auto prior = std::make_shared<const rehab::Model>(rehab::io::load_model("population.yaml"));
//   rehab::calibration::Result r =
//       rehab::calibration::calibrate_blended(other_pair, prior, params,
//       rehab::MapperMode::kWholeCyclePhase);
//   r.model.blend->self_weight;   // 0: the prior alone ... 1: self alone
//
// Pure: no files. The caller fills blend.prior_path / prior_sha256 and the provenance.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "rehab/calibration/calibrate.hpp"

namespace rehab::calibration {

// The weights the cross-validation tries for the self model: 0, 0.1, ..., 1.
inline constexpr int kBlendWeightSteps = 10;

// Held-out folds: one per trial when there are >= 2 trials; else the one trial cut into `cycle_folds`
// contiguous pieces of whole cycles (each held out in turn, the others calibrating as separate trials).
// For every fold the self model is calibrated mirrored on the rest, and the held-out pair is played (in
// `mode`, as the rig would) with the self weight at every step; the errors are pooled over the folds and the
// weight with the lowest mean of hip and knee concurrent RMSE wins, ties going to the prior (lower weight).
// The returned model is calibrate_mirrored(other_pair) with blend set (folds, cv figures, prior).
// A fold whose training part cannot be calibrated (too few cycles) is left out, counted in
// blend.folds_unfitted and named in the warnings; with none left the weight is 0 (the prior), with a warning.
// Throws InputError when the prior is for another side than the model, is itself a blend, disagrees with
// params in Fourier order or curve samples, or calibrate_mirrored(other_pair) throws.
// The self model's held-out played error within one session (the self session's quality report): the same
// folds as calibrate_blended (one per trial with >= 2 trials, else `cycle_folds` pieces of the one trial),
// each calibrated mirrored on the rest and its held-out pair played in `mode` as the driven side. Folds whose
// training part cannot be calibrated are counted in folds_unfitted (and named in warnings); with none scored
// the RMSEs are NaN. Throws InputError when there are no trials or a trial is too short to cut.
struct SelfCrossValidation {
  std::string folds;  // "trials" or "cycles"
  int fold_count = 0;
  int folds_unfitted = 0;
  int cycles_scored = 0;                 // held-out cycles played
  double hip_concurrent_rmse_deg = 0.0;  // pooled over the scored folds
  double knee_concurrent_rmse_deg = 0.0;
  std::vector<std::string> warnings;
};
SelfCrossValidation cross_validate_self(const std::vector<Trial>& other_pair, const MethodParams& params,
                                        MapperMode mode, int cycle_folds = 5);

Result calibrate_blended(const std::vector<Trial>& other_pair, std::shared_ptr<const Model> prior,
                         const MethodParams& params, MapperMode mode, int cycle_folds = 5);

}  // namespace rehab::calibration
