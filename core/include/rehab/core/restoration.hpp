// Feature restoration: from an arm cycle's features to the leg cycle the rig plays next.
//
//   rehab::RestoredCycle r = rehab::restore(model, rehab::MapperMode::kPaper, arm_cycle);
//   double hip = r.curve.hip.evaluate(phase);     // phase = (t - start) / r.period_s, wraps
#pragma once

#include <Eigen/Core>

#include "rehab/core/model.hpp"

namespace rehab {

struct RestoredCycle {
  MapperMode mode = MapperMode::kPaper;
  LegCurve curve;
  double period_s = 0.0;
  Eigen::Vector4d predicted_features = Eigen::Vector4d::Zero();  // y' (paper); the mean curve's (baseline)
  Eigen::Vector4d weights = Eigen::Vector4d::Zero();             // a_k (paper); unused for baseline
  // The arm cycle lay outside what calibration saw (whole-cycle distance beyond its limit): the mode fell
  // back to the baseline curve instead of extrapolating. Never set in paper mode, the unmodified reference.
  bool out_of_calibration = false;
  // Whole-cycle modes: the weight of the baseline curve in the played one (Model::baseline_guard), 0..1.
  double baseline_shrink = 0.0;
};

// What restoration knows about the arm cycle that just closed.
struct ArmCycle {
  Eigen::Vector4d features = Eigen::Vector4d::Zero();  // x: shoulder trough, peak, elbow trough, peak
  double duration_s = 0.0;
  Eigen::VectorXd shoulder_curve;  // time-normalised, reference.curve_samples points
  Eigen::VectorXd elbow_curve;
};

// paper:       y' = T x + b; solve y' = sum a_k ybar_k; curve = sum a_k f_k; period = calibration mean cycle.
// baseline:    the mean calibration curve; period = the arm cycle just completed.
// paper-timed: the paper's curve; period = the arm cycle just completed.
// whole-cycle: leg Fourier coefficients predicted from the whole arm cycle; period = the arm cycle.
// whole-cycle-phase: the same curve (the mapper plays it at the arm's estimated phase, not by the clock).
RestoredCycle restore(const Model& model, MapperMode mode, const ArmCycle& arm);

// Linear combination of curves by coefficients (all series must share their order).
LegCurve combine(const std::vector<LegCurve>& curves, const Eigen::VectorXd& weights);

}  // namespace rehab
