#include "rehab/core/restoration.hpp"

#include <Eigen/LU>

namespace rehab {

LegCurve combine(const std::vector<LegCurve>& curves, const Eigen::VectorXd& weights) {
  Eigen::VectorXd hip = Eigen::VectorXd::Zero(curves.front().hip.coefficients().size());
  Eigen::VectorXd knee = Eigen::VectorXd::Zero(curves.front().knee.coefficients().size());
  for (std::size_t k = 0; k < curves.size(); ++k) {
    hip += weights[static_cast<Eigen::Index>(k)] * curves[k].hip.coefficients();
    knee += weights[static_cast<Eigen::Index>(k)] * curves[k].knee.coefficients();
  }
  return LegCurve{FourierSeries(hip), FourierSeries(knee)};
}

RestoredCycle restore(const Model& model, MapperMode mode, const Eigen::Vector4d& arm_features,
                      double arm_cycle_s) {
  RestoredCycle r;
  r.mode = mode;
  switch (mode) {
    case MapperMode::kPaper: {
      r.predicted_features = model.map.apply(arm_features);
      r.weights = model.reference_vectors.fullPivLu().solve(r.predicted_features);
      r.curve = combine(model.reference_curves, r.weights);
      r.period_s = model.mean_cycle_s;
      break;
    }
    case MapperMode::kBaseline: {
      r.curve = model.mean_curve;
      r.period_s = arm_cycle_s;
      break;
    }
  }
  return r;
}

}  // namespace rehab
