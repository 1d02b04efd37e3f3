#include "rehab/core/model.hpp"

#include <cmath>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/core/phase_estimator.hpp"

namespace rehab {

namespace {

void require_curve(const LegCurve& c, int order, const std::string& field) {
  require(c.hip.order() == order && c.knee.order() == order,
          "model field " + field + ": Fourier order must be " + std::to_string(order));
  require(c.hip.coefficients().allFinite() && c.knee.coefficients().allFinite(),
          "model field " + field + ": coefficients must be finite");
}

}  // namespace

void validate(const Model& m) {
  validate(m.params);
  require(std::isfinite(m.rate_hz) && m.rate_hz > 0.0, "model field rate_hz must be > 0");
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const auto& b = m.rate_bounds[c];
    require(std::isfinite(b.lower_deg_s) && std::isfinite(b.upper_deg_s) && b.lower_deg_s < b.upper_deg_s,
            std::string("model field rate_bounds.") + kChannelNames[c] + ": need finite lower < upper");
  }
  require(m.map.T.allFinite() && m.map.b.allFinite(), "model field linear_map: T and b must be finite");
  const auto k = m.cluster_centroids.rows();
  require(k >= 1 && m.cluster_centroids.cols() == 8, "model field clusters.centroids must be k x 8, k >= 1");
  require(static_cast<Eigen::Index>(m.cluster_sizes.size()) == k,
          "model field clusters.sizes must have one entry per centroid");
  const int count = m.params.reference.count;
  require(static_cast<int>(m.representatives.size()) == count,
          "model field references.clusters must list " + std::to_string(count) + " clusters");
  for (int r : m.representatives)
    require(r >= 0 && r < k,
            "model field references.clusters: cluster index " + std::to_string(r) + " out of range");
  require(static_cast<int>(m.reference_curves.size()) == count,
          "model field references.curves must have " + std::to_string(count) + " curves");
  const int order = m.params.reference.fourier_order;
  for (std::size_t i = 0; i < m.reference_curves.size(); ++i)
    require_curve(m.reference_curves[i], order, "references.curves[" + std::to_string(i) + "]");
  require_curve(m.mean_curve, order, "baseline.mean_curve");
  require(m.reference_vectors.allFinite(), "model field references.vectors must be finite");
  const WholeCycleMap& w = m.whole_cycle;
  require(w.empty() || (w.input_mean.size() == w.weights.rows() && w.input_scale.size() == w.weights.rows() &&
                        w.output_mean.size() == w.weights.cols() && w.input_min.size() == w.weights.rows() &&
                        w.input_max.size() == w.weights.rows() && (w.input_scale.array() > 0).all() &&
                        w.weights.allFinite() && std::isfinite(w.distance_limit)),
          "model field whole_cycle: sizes must agree, scales be > 0 and numbers finite");
  require(
      w.calibration_z.rows() == w.calibration_targets.rows() &&
          (w.calibration_z.rows() == 0 ||
           (w.calibration_z.cols() == w.weights.rows() && w.calibration_targets.cols() == w.weights.cols() &&
            w.calibration_z.allFinite() && w.calibration_targets.allFinite())),
      "model field whole_cycle.neighbours: the stored cycles' inputs and targets must agree in number and "
      "size"
      " with the map and be finite");
  require(
      w.neighbours >= 0 && w.neighbour_weight >= 0.0 && w.neighbour_weight <= 1.0 &&
          (w.neighbour_weight == 0.0 || w.calibration_z.rows() > 0),
      "model field whole_cycle: neighbours must be >= 0, neighbour_weight in [0, 1], and a weight > 0 needs"
      " stored cycles");
  const BaselineGuard& g = m.baseline_guard;
  require(g.floor >= 0.0 && g.floor <= 1.0 && g.start >= 0.0 && std::isfinite(g.start) && g.span >= 0.0 &&
              std::isfinite(g.span) && std::isfinite(g.cv_rmse_deg) && std::isfinite(g.cv_rmse_off_deg),
          "model field baseline_guard: floor must be in [0, 1], start and span finite and >= 0");
  bool map_ok = m.phase_map.size() == kPhaseMapPoints && m.phase_map.allFinite() && m.phase_map[0] == 0.0 &&
                m.phase_map[kPhaseMapPoints - 1] == 1.0;
  for (Eigen::Index j = 1; map_ok && j < m.phase_map.size(); ++j)
    map_ok = m.phase_map[j] >= m.phase_map[j - 1];
  require(map_ok, "model field phase.map must be " + std::to_string(kPhaseMapPoints) +
                      " non-decreasing numbers from 0 to 1");
  require(std::isfinite(m.mean_cycle_s) && m.mean_cycle_s > 0.0, "model field cycles.mean_s must be > 0");
  require(m.calibration_features.cols() == 8 || m.calibration_features.size() == 0,
          "model field calibration.features must have 8 columns");
  require(static_cast<Eigen::Index>(m.calibration_labels.size()) == m.calibration_features.rows(),
          "model field calibration.labels must have one label per feature row");
  if (m.blend) {
    const ModelBlend& b = *m.blend;
    require(std::isfinite(b.self_weight) && b.self_weight >= 0.0 && b.self_weight <= 1.0,
            "model field blend.self_weight must be in [0, 1]");
    require(b.prior != nullptr, "model field blend.prior: a blend needs its prior model");
    require(!b.prior->blend, "model field blend.prior: the prior must not itself be a blend");
    require(b.prior->side == m.side, "model field blend.prior: the prior is for " +
                                         std::string(to_string(b.prior->side)) + ", the model for " +
                                         std::string(to_string(m.side)));
    require(b.prior->params.reference.fourier_order == order &&
                b.prior->params.reference.curve_samples == m.params.reference.curve_samples,
            "model field blend.prior: the prior's reference.fourier_order and curve_samples must be the "
            "model's (" +
                std::to_string(order) + ", " + std::to_string(m.params.reference.curve_samples) + ")");
    validate(*b.prior);
  }
}

}  // namespace rehab
