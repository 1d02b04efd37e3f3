#include "rehab/core/restoration.hpp"

#include <Eigen/LU>
#include <algorithm>

#include "rehab/core/baseline_guard.hpp"
#include "rehab/core/whole_cycle.hpp"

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

namespace {

void restore_paper(const Model& model, const ArmCycle& arm, RestoredCycle& r) {
  r.predicted_features = model.map.apply(arm.features);
  r.weights = model.reference_vectors.fullPivLu().solve(r.predicted_features);
  r.curve = combine(model.reference_curves, r.weights);
}

// The series mapped affinely so that its minimum lands on `lo` and its maximum on `hi`.
FourierSeries through_extremes(const FourierSeries& f, double lo, double hi) {
  const double f_max = f.evaluate(f.argmax());
  const double f_min = -FourierSeries(-f.coefficients()).evaluate(FourierSeries(-f.coefficients()).argmax());
  const double gain = f_max - f_min > 1e-9 ? (hi - lo) / (f_max - f_min) : 1.0;
  Eigen::VectorXd c = gain * f.coefficients();
  c[0] = lo + gain * (f.coefficients()[0] - f_min);
  return FourierSeries(c);
}

void restore_shape(const Model& model, const ArmCycle& arm, RestoredCycle& r) {
  Eigen::Vector4d y = model.map.apply(arm.features);
  if (model.calibration_features.rows() > 0) {  // never extremes outside what calibration saw
    const Eigen::MatrixXd leg = model.calibration_features.rightCols(4);
    y = y.cwiseMax(leg.colwise().minCoeff().transpose()).cwiseMin(leg.colwise().maxCoeff().transpose());
  }
  r.predicted_features = y;
  // y = (hip trough, hip peak, knee peak, knee trough)
  r.curve = LegCurve{through_extremes(model.mean_curve.hip, y[0], std::max(y[0], y[1])),
                     through_extremes(model.mean_curve.knee, y[3], std::max(y[3], y[2]))};
}

LegCurve split_coefficients(const Eigen::VectorXd& c) {
  const Eigen::Index half = c.size() / 2;
  return LegCurve{FourierSeries(c.head(half)), FourierSeries(c.tail(half))};
}

// The unlike-walker guard (baseline_guard.hpp): the curve shrunk toward the baseline's by the weight the
// calibration's cross-validation chose for this arm cycle's distance.
void guard_toward_baseline(const Model& model, const Eigen::VectorXd& inputs, RestoredCycle& r) {
  if (model.baseline_guard.off()) return;
  const double w = guard_weight(model.baseline_guard, model.whole_cycle, inputs);
  r.baseline_shrink = w;
  if (w <= 0.0) return;
  r.curve = LegCurve{
      FourierSeries((1.0 - w) * r.curve.hip.coefficients() + w * model.mean_curve.hip.coefficients()),
      FourierSeries((1.0 - w) * r.curve.knee.coefficients() + w * model.mean_curve.knee.coefficients())};
}

}  // namespace

namespace {
RestoredCycle restore_alone(const Model& model, MapperMode mode, const ArmCycle& arm);
}  // namespace

RestoredCycle restore(const Model& model, MapperMode mode, const ArmCycle& arm) {
  RestoredCycle r = restore_alone(model, mode, arm);
  if (!model.blend) return r;
  // The blend: the same arm cycle restored by the prior, and the two curves mixed; timing stays the self
  // model's (the patient's cycle), as do the flags of the self restoration.
  const double a = model.blend->self_weight;
  const RestoredCycle p = restore_alone(*model.blend->prior, mode, arm);
  r.curve =
      LegCurve{FourierSeries(a * r.curve.hip.coefficients() + (1.0 - a) * p.curve.hip.coefficients()),
               FourierSeries(a * r.curve.knee.coefficients() + (1.0 - a) * p.curve.knee.coefficients())};
  return r;
}

namespace {

RestoredCycle restore_alone(const Model& model, MapperMode mode, const ArmCycle& arm) {
  RestoredCycle r;
  r.mode = mode;
  r.period_s = arm.duration_s;
  if (mode != MapperMode::kPaper && mode != MapperMode::kBaseline && !model.whole_cycle.empty() &&
      arm.shoulder_curve.size() > 0) {
    const Eigen::VectorXd u =
        whole_cycle_inputs(arm.shoulder_curve, arm.elbow_curve, arm.duration_s, model.whole_cycle.arm_order,
                           model.whole_cycle.range_normalised);
    const bool whole_cycle = mode == MapperMode::kWholeCycle || mode == MapperMode::kWholeCyclePhase;
    if (model.whole_cycle.unusual(u)) {
      // Unusual arm (e.g. two arm swings per stride): play the mean curve at a pace calibration saw.
      r.out_of_calibration = true;
      // Or, when asked, the calibration cycles whose arm came closest: a style seen in calibration that
      // resembles this one is nearer than the pooled mean.
      r.curve = model.params.whole_cycle.neighbour_fallback == 1 && model.whole_cycle.has_neighbours()
                    ? split_coefficients(model.whole_cycle.neighbour_prediction(u))
                    : model.mean_curve;
      r.period_s = std::clamp(arm.duration_s, model.mean_cycle_s - 3.0 * model.std_cycle_s,
                              model.mean_cycle_s + 3.0 * model.std_cycle_s);
      if (whole_cycle) guard_toward_baseline(model, u, r);
      return r;
    }
    if (whole_cycle) {
      r.curve = split_coefficients(model.whole_cycle.predict(u));
      guard_toward_baseline(model, u, r);
      return r;
    }
  }
  switch (mode) {
    case MapperMode::kPaper:
      restore_paper(model, arm, r);
      r.period_s = model.mean_cycle_s;  // the paper's fixed output period
      break;
    case MapperMode::kPaperTimed:
      restore_paper(model, arm, r);
      break;
    case MapperMode::kShape:
      restore_shape(model, arm, r);
      break;
    case MapperMode::kBaseline:
    case MapperMode::kWholeCycle:  // only reached when the model has no whole-cycle map
    case MapperMode::kWholeCyclePhase:
      r.curve = model.mean_curve;
      r.out_of_calibration = mode != MapperMode::kBaseline;
      break;
  }
  return r;
}

}  // namespace

}  // namespace rehab
