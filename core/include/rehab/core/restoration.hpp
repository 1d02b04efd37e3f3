// Feature restoration: from an arm cycle's features to the leg cycle the rig plays next.
//
//   rehab::RestoredCycle r = rehab::restore(model, rehab::MapperMode::kPaper, arm_x, arm_cycle_s);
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
};

// paper:    y' = T x + b; solve y' = sum a_k ybar_k; curve = sum a_k f_k; period = calibration mean cycle.
// baseline: the mean calibration curve; period = the arm cycle just completed.
RestoredCycle restore(const Model& model, MapperMode mode, const Eigen::Vector4d& arm_features,
                      double arm_cycle_s);

// Linear combination of curves by coefficients (all series must share their order).
LegCurve combine(const std::vector<LegCurve>& curves, const Eigen::VectorXd& weights);

}  // namespace rehab
