// Whole-cycle mapping: the information the four extremes throw away. Inputs are the time-normalised shoulder
// and elbow curves of an arm cycle (their Fourier coefficients) and the cycle's duration; outputs are the leg
// curve's Fourier coefficients (hip, then knee). Ridge regression on standardised inputs, its strength chosen
// by cross-validation over calibration trials (folds never split a trial). The ridge prediction can be
// blended with the leg curves of the k nearest calibration cycles (inverse-distance weighted, standardised
// inputs): k and the blend weight are chosen by the same grouped cross-validation, jointly with the ridge
// strength, so a weight of 0 (ridge alone) is kept unless the neighbours predict held-out trials better.
//
//   Eigen::VectorXd u = rehab::whole_cycle_inputs(shoulder_curve, elbow_curve, duration_s, 4, false);
//   rehab::WholeCycleMap map = rehab::fit_whole_cycle(U, Y, trial_of_row, 5, 4, 16);
//   Eigen::VectorXd leg_coefficients = map.predict(u);
//   bool unusual = map.unusual(u);       // outside what calibration saw: do not map it
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "rehab/core/neighbour_index.hpp"

namespace rehab {

struct WholeCycleMap {
  int arm_order = 0;
  bool range_normalised = false;  // the input form whole_cycle_inputs was given (chosen by cross-validation)
  Eigen::VectorXd input_mean;     // per input
  Eigen::VectorXd input_scale;    // per input (standard deviation; 1 where an input never varied)
  Eigen::VectorXd output_mean;    // per output
  Eigen::MatrixXd weights;        // inputs x outputs, on standardised inputs
  double lambda = 0.0;            // ridge strength chosen by cross-validation
  double cv_rmse_deg = 0.0;       // cross-validated leg-curve RMSE at lambda (hip and knee pooled)
  Eigen::VectorXd input_min;      // calibration range of each input: predictions never extrapolate past it
  Eigen::VectorXd input_max;
  double distance_limit =
      0.0;  // 1.5 x the largest calibration shape distance(); beyond it a cycle is unusual
  // Neighbour blend, chosen by cross-validation: prediction = (1 - neighbour_weight) x ridge +
  // neighbour_weight x the inverse-distance-weighted mean target of the `neighbours` nearest calibration
  // cycles. neighbour_weight = 0 (and no stored cycles) is the ridge alone.
  int neighbours = 0;
  double neighbour_weight = 0.0;
  Eigen::MatrixXd calibration_z;        // cycles x inputs: standardised calibration inputs
  Eigen::MatrixXd calibration_targets;  // cycles x outputs
  // The neighbour search over calibration_z, built by index_neighbours() (fit_whole_cycle and the model
  // reader call it). It is exact, so it changes no result: without it (or when calibration_z has since
  // changed size) neighbour_prediction scans every cycle. Shared by copies; call index_neighbours() again
  // after changing calibration_z.
  std::shared_ptr<const NeighbourIndex> neighbour_index;

  bool empty() const { return weights.size() == 0; }
  // Inputs are first clamped to the calibration range, so a slower or larger swing than calibration saw
  // gives the nearest calibrated leg shape, never an extrapolated one.
  Eigen::VectorXd predict(const Eigen::VectorXd& inputs) const;
  // The inverse-distance-weighted mean target of the `neighbours` nearest calibration cycles (clamped,
  // standardised inputs). Requires stored calibration cycles.
  Eigen::VectorXd neighbour_prediction(const Eigen::VectorXd& inputs) const;
  bool has_neighbours() const { return neighbours > 0 && calibration_z.rows() > 0; }
  void index_neighbours();
  // Root-mean-square of the standardised arm-shape inputs (duration excluded: pace is allowed to change).
  double distance(const Eigen::VectorXd& inputs) const;
  // An arm pattern calibration never saw: a shape beyond distance_limit, or a cycle shorter than 0.75 x the
  // shortest calibration cycle (two arm swings per stride, tremor).
  bool unusual(const Eigen::VectorXd& inputs) const;
};

// [shoulder Fourier coefficients, elbow Fourier coefficients, duration_s]; curves sampled at j / n.
// Range-normalised: [shoulder a0, shoulder harmonics / shoulder range, elbow a0, elbow harmonics / elbow
// range, shoulder range, elbow range, duration_s] (calibration picks the form by cross-validation).
Eigen::VectorXd whole_cycle_inputs(const Eigen::VectorXd& shoulder_curve, const Eigen::VectorXd& elbow_curve,
                                   double duration_s, int arm_order, bool range_normalised);

// Number of inputs whole_cycle_inputs gives.
inline long whole_cycle_input_count(int arm_order, bool range_normalised) {
  return 2 * (2 * static_cast<long>(arm_order) + 1) + (range_normalised ? 3 : 1);
}

// Rows of `inputs` and `targets` are cycles; `groups[i]` is the trial of row i. Outputs whose columns hold
// Fourier coefficients of two joints are weighted as the curve RMSE they produce (a0: 1, others: 1/2).
// `max_neighbours` bounds the k tried for the neighbour blend (0: ridge alone, no cycles stored).
// Throws InputError with fewer than 4 rows.
WholeCycleMap fit_whole_cycle(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                              const std::vector<int>& groups, int folds, int arm_order, int max_neighbours);

// The hyper-parameters fit_whole_cycle's cross-validation chooses (WholeCycleMap's fields of those names).
struct WholeCycleChoice {
  double lambda = 0.0;
  int neighbours = 0;  // 0: ridge alone, no calibration cycles stored
  double neighbour_weight = 0.0;
};
inline WholeCycleChoice choice_of(const WholeCycleMap& map) {
  return {map.lambda, map.neighbours, map.neighbour_weight};
}

// The map fit_whole_cycle fits once its cross-validation has chosen `choice`, without that
// cross-validation (cv_rmse_deg stays 0): the unlike-walker guard's refits of a large calibration.
// Throws InputError with fewer than 4 rows.
WholeCycleMap fit_whole_cycle_at(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets, int arm_order,
                                 const WholeCycleChoice& choice);

// Inverse-distance-weighted mean of the rows of `targets` belonging to the k rows of `z` nearest to `query`.
Eigen::VectorXd nearest_mean(const Eigen::MatrixXd& z, const Eigen::MatrixXd& targets,
                             const Eigen::VectorXd& query, int k);

// The same for every k of `ks` (ascending) at once, one row per k: one search for the largest k, the smaller
// ones from its prefix (the cross-validation tries ten k per held-out cycle). Nearest first, ties by the
// lower row (nearest_by_scan).
Eigen::MatrixXd nearest_means(const Eigen::MatrixXd& z, const Eigen::MatrixXd& targets,
                              const Eigen::VectorXd& query, const std::vector<int>& ks);
// The same through an index of the rows of z (the same result, found without a scan of every row).
Eigen::MatrixXd nearest_means(const NeighbourIndex& index, const Eigen::MatrixXd& targets,
                              const Eigen::VectorXd& query, const std::vector<int>& ks);

}  // namespace rehab
