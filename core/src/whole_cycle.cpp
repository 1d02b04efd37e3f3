#include "rehab/core/whole_cycle.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/core/folds.hpp"
#include "rehab/core/fourier.hpp"

namespace rehab {

Eigen::VectorXd whole_cycle_inputs(const Eigen::VectorXd& shoulder_curve, const Eigen::VectorXd& elbow_curve,
                                   double duration_s, int arm_order, bool range_normalised) {
  Eigen::VectorXd s = FourierSeries::fit(shoulder_curve, arm_order).coefficients();
  Eigen::VectorXd e = FourierSeries::fit(elbow_curve, arm_order).coefficients();
  if (!range_normalised) {
    Eigen::VectorXd u(s.size() + e.size() + 1);
    u << s, e, duration_s;
    return u;
  }
  // Shape apart from size: the harmonics over the curve's range, the ranges as inputs of their own.
  const double rs = std::max(shoulder_curve.maxCoeff() - shoulder_curve.minCoeff(), 1e-6);
  const double re = std::max(elbow_curve.maxCoeff() - elbow_curve.minCoeff(), 1e-6);
  s.tail(s.size() - 1) /= rs;
  e.tail(e.size() - 1) /= re;
  Eigen::VectorXd u(s.size() + e.size() + 3);
  u << s, e, rs, re, duration_s;
  return u;
}

namespace {

// The inverse-distance-weighted mean target of the first count(k) of `near` (nearest first), per k of `ks`.
Eigen::MatrixXd means_of(const std::vector<Neighbour>& near, const Eigen::MatrixXd& targets,
                         const std::vector<int>& ks) {
  Eigen::MatrixXd means(static_cast<Eigen::Index>(ks.size()), targets.cols());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(targets.cols());
  double total = 0.0;
  std::size_t taken = 0;
  for (std::size_t r = 0; r < ks.size(); ++r) {
    for (const std::size_t count =
             std::clamp<std::size_t>(static_cast<std::size_t>(std::max(ks[r], 1)), 1, near.size());
         taken < count; ++taken) {
      // The floor keeps an exact match finite; it then dominates, as it should.
      const double w = 1.0 / std::max(std::sqrt(near[taken].d2), 1e-9);
      sum += w * targets.row(near[taken].row).transpose();
      total += w;
    }
    means.row(static_cast<Eigen::Index>(r)) = (sum / total).transpose();
  }
  return means;
}

void require_ascending(const std::vector<int>& ks) {
  require(!ks.empty() && std::is_sorted(ks.begin(), ks.end()),
          "nearest_means: ks must be ascending, not empty");
}

}  // namespace

Eigen::MatrixXd nearest_means(const Eigen::MatrixXd& z, const Eigen::MatrixXd& targets,
                              const Eigen::VectorXd& query, const std::vector<int>& ks) {
  require_ascending(ks);
  return means_of(nearest_by_scan(z, query, ks.back()), targets, ks);
}

Eigen::MatrixXd nearest_means(const NeighbourIndex& index, const Eigen::MatrixXd& targets,
                              const Eigen::VectorXd& query, const std::vector<int>& ks) {
  require_ascending(ks);
  std::vector<Neighbour> near;
  index.nearest(query, ks.back(), near);
  return means_of(near, targets, ks);
}

Eigen::VectorXd nearest_mean(const Eigen::MatrixXd& z, const Eigen::MatrixXd& targets,
                             const Eigen::VectorXd& query, int k) {
  return nearest_means(z, targets, query, {k}).row(0).transpose();
}

namespace {

Eigen::VectorXd standardised_clamped(const WholeCycleMap& m, const Eigen::VectorXd& inputs) {
  const Eigen::VectorXd clamped = inputs.cwiseMax(m.input_min).cwiseMin(m.input_max);
  return (clamped - m.input_mean).cwiseQuotient(m.input_scale);
}

}  // namespace

Eigen::VectorXd WholeCycleMap::neighbour_prediction(const Eigen::VectorXd& inputs) const {
  require(has_neighbours(), "whole-cycle mapping: no calibration cycles stored for the neighbour prediction");
  const Eigen::VectorXd z = standardised_clamped(*this, inputs);
  if (neighbour_index && neighbour_index->size() == calibration_z.rows())
    return nearest_means(*neighbour_index, calibration_targets, z, {neighbours}).row(0).transpose();
  return nearest_mean(calibration_z, calibration_targets, z, neighbours);
}

void WholeCycleMap::index_neighbours() {
  neighbour_index =
      calibration_z.rows() > 0 ? std::make_shared<const NeighbourIndex>(calibration_z) : nullptr;
}

Eigen::VectorXd WholeCycleMap::predict(const Eigen::VectorXd& inputs) const {
  const Eigen::VectorXd ridge = output_mean + weights.transpose() * standardised_clamped(*this, inputs);
  if (neighbour_weight <= 0.0 || !has_neighbours()) return ridge;
  return (1.0 - neighbour_weight) * ridge + neighbour_weight * neighbour_prediction(inputs);
}

double WholeCycleMap::distance(const Eigen::VectorXd& inputs) const {
  const Eigen::Index shape = inputs.size() - 1;  // the last input is the duration
  const Eigen::VectorXd z =
      (inputs.head(shape) - input_mean.head(shape)).cwiseQuotient(input_scale.head(shape));
  return std::sqrt(z.squaredNorm() / static_cast<double>(shape));
}

bool WholeCycleMap::unusual(const Eigen::VectorXd& inputs) const {
  const Eigen::Index last = inputs.size() - 1;
  return distance(inputs) > distance_limit || inputs[last] < 0.75 * input_min[last];
}

namespace {

// Weight of each output column in the curve mean-square error: a0 counts fully, each cos/sin term by half
// (Parseval). The columns hold two series of equal length one after the other.
Eigen::VectorXd parseval_weights(Eigen::Index outputs) {
  Eigen::VectorXd w = Eigen::VectorXd::Constant(outputs, 0.5);
  const Eigen::Index per_joint = outputs / 2;
  w[0] = 1.0;
  if (per_joint > 0 && per_joint < outputs) w[per_joint] = 1.0;
  return w / 2.0;  // mean over the two joints
}

// Held-out cycles scored per cross-validation fold, at most (see fit_whole_cycle).
constexpr std::size_t kMaxScoredPerFold = 2000;

struct Standardised {
  Eigen::VectorXd mean, scale;
  Eigen::MatrixXd z;
};

Standardised standardise(const Eigen::MatrixXd& x) {
  Standardised s;
  s.mean = x.colwise().mean().transpose();
  s.scale.resize(x.cols());
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    const double var = (x.col(c).array() - s.mean[c]).square().sum() /
                       std::max<double>(1.0, static_cast<double>(x.rows() - 1));
    s.scale[c] = var > 1e-12 ? std::sqrt(var) : 1.0;
  }
  s.z = (x.rowwise() - s.mean.transpose()).array().rowwise() / s.scale.transpose().array();
  return s;
}

// Ridge weights for every lambda from one SVD: W = V diag(s / (s^2 + lambda)) U^T Yc.
class RidgePath {
 public:
  RidgePath(const Eigen::MatrixXd& z, const Eigen::MatrixXd& yc)
      : svd_(z, Eigen::ComputeThinU | Eigen::ComputeThinV), uty_(svd_.matrixU().transpose() * yc) {}
  Eigen::MatrixXd weights(double lambda) const {
    const Eigen::VectorXd s = svd_.singularValues();
    const Eigen::VectorXd f = s.array() / (s.array().square() + lambda);
    return svd_.matrixV() * f.asDiagonal() * uty_;
  }

 private:
  Eigen::JacobiSVD<Eigen::MatrixXd> svd_;
  Eigen::MatrixXd uty_;
};

Eigen::MatrixXd rows(const Eigen::MatrixXd& m, const std::vector<Eigen::Index>& idx) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(idx.size()), m.cols());
  for (std::size_t i = 0; i < idx.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = m.row(idx[i]);
  return out;
}

}  // namespace

WholeCycleMap fit_whole_cycle(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                              const std::vector<int>& groups, int folds, int arm_order, int max_neighbours) {
  const Eigen::Index m = inputs.rows();
  require(m >= 4 && targets.rows() == m && static_cast<Eigen::Index>(groups.size()) == m,
          "whole-cycle mapping: need at least 4 cycles with inputs, targets and groups of equal length");
  require(inputs.allFinite() && targets.allFinite(),
          "whole-cycle mapping: inputs and targets must be finite");
  const Eigen::VectorXd w = parseval_weights(targets.cols());

  // Folds by trial (never split one), or by cycle when there are fewer trials than folds.
  const std::vector<int> fold_of = group_folds(groups, folds);

  std::vector<double> grid;
  for (int e = -12; e <= 16; ++e) grid.push_back(std::pow(10.0, e / 4.0));  // 1e-3 .. 1e4
  // k for the neighbour blend: roughly geometric, up to max_neighbours; the blend weight in steps of 0.1.
  std::vector<int> ks;
  for (int k : {1, 2, 3, 4, 6, 8, 12, 16, 24, 32})
    if (k <= max_neighbours) ks.push_back(k);
  std::vector<double> blends{0.0};
  if (!ks.empty())
    for (int b = 1; b <= 10; ++b) blends.push_back(b / 10.0);
  const std::size_t nk = std::max<std::size_t>(ks.size(), 1), nb = blends.size();
  const auto at = [&](std::size_t l, std::size_t k, std::size_t b) { return (l * nk + k) * nb + b; };
  std::vector<double> sse(grid.size() * nk * nb, 0.0);
  for (int f = 0; f < folds; ++f) {
    std::vector<Eigen::Index> train, held_out;
    for (Eigen::Index i = 0; i < m; ++i) (fold_of[i] == f ? held_out : train).push_back(i);
    if (held_out.empty() || train.size() < 2) continue;
    // Every held-out cycle is scored up to kMaxScoredPerFold; beyond, an evenly spaced sample of them (in
    // trial order, so every trial of the fold is in it): the error estimate is then as good, and the
    // neighbour searches, one per scored cycle in a tree of the training cycles, stay a bounded number.
    std::vector<Eigen::Index> test;
    const std::size_t stride = (held_out.size() + kMaxScoredPerFold - 1) / kMaxScoredPerFold;
    for (std::size_t j = 0; j < held_out.size(); j += stride) test.push_back(held_out[j]);
    const double fold_weight = static_cast<double>(held_out.size()) / static_cast<double>(test.size());
    const Standardised s = standardise(rows(inputs, train));
    const Eigen::MatrixXd ytr = rows(targets, train);
    const Eigen::VectorXd ymean = ytr.colwise().mean().transpose();
    const RidgePath path(s.z, ytr.rowwise() - ymean.transpose());
    const Eigen::MatrixXd zte =
        (rows(inputs, test).rowwise() - s.mean.transpose()).array().rowwise() / s.scale.transpose().array();
    const Eigen::MatrixXd yte = rows(targets, test).rowwise() - ymean.transpose();
    std::vector<Eigen::MatrixXd> near(ks.size(), Eigen::MatrixXd(zte.rows(), yte.cols()));
    if (!ks.empty()) {
      const NeighbourIndex index(s.z);  // n log n to build; a query skips the balls too far to matter
      for (Eigen::Index i = 0; i < zte.rows(); ++i) {
        const Eigen::MatrixXd means = nearest_means(index, ytr, zte.row(i).transpose(), ks);
        for (std::size_t k = 0; k < ks.size(); ++k)
          near[k].row(i) = means.row(static_cast<Eigen::Index>(k)) - ymean.transpose();
      }
    }
    // Weighted inner product over all cells: the curve mean-square error of a coefficient error matrix.
    const auto dot = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
      return fold_weight * ((a.array() * b.array()).rowwise() * w.transpose().array()).sum();
    };
    for (std::size_t l = 0; l < grid.size(); ++l) {
      // Blend beta of ridge R and neighbours N: the error yte - R - beta (N - R) = A - beta D, so its SSE
      // is |A|^2 - 2 beta <A, D> + beta^2 |D|^2: three products per (lambda, k) cover every beta.
      const Eigen::MatrixXd a = yte - zte * path.weights(grid[l]);
      const double aa = dot(a, a);
      for (std::size_t k = 0; k < nk; ++k) {
        sse[at(l, k, 0)] += aa;
        if (ks.empty()) continue;
        const Eigen::MatrixXd d = near[k] - (yte - a);
        const double ad = dot(a, d), dd = dot(d, d);
        for (std::size_t b = 1; b < nb; ++b)
          sse[at(l, k, b)] += aa - 2.0 * blends[b] * ad + blends[b] * blends[b] * dd;
      }
    }
  }
  // Ties keep the first: the smallest lambda, k and blend weight (ridge alone before any neighbours).
  const auto best = static_cast<std::size_t>(std::min_element(sse.begin(), sse.end()) - sse.begin());
  const std::size_t best_l = best / (nk * nb), best_k = (best / nb) % nk, best_b = best % nb;

  const WholeCycleChoice choice{grid[best_l], ks.empty() ? 0 : ks[best_k], blends[best_b]};
  WholeCycleMap map = fit_whole_cycle_at(inputs, targets, arm_order, choice);
  map.cv_rmse_deg = std::sqrt(sse[best] / static_cast<double>(m));
  return map;
}

WholeCycleMap fit_whole_cycle_at(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets, int arm_order,
                                 const WholeCycleChoice& choice) {
  const Eigen::Index m = inputs.rows();
  require(m >= 4 && targets.rows() == m,
          "whole-cycle mapping: need at least 4 cycles with inputs and targets of equal length");
  require(inputs.allFinite() && targets.allFinite(),
          "whole-cycle mapping: inputs and targets must be finite");
  WholeCycleMap map;
  map.arm_order = arm_order;
  const Standardised s = standardise(inputs);
  map.input_mean = s.mean;
  map.input_scale = s.scale;
  map.input_min = inputs.colwise().minCoeff().transpose();
  map.input_max = inputs.colwise().maxCoeff().transpose();
  map.output_mean = targets.colwise().mean().transpose();
  map.lambda = choice.lambda;
  map.weights = RidgePath(s.z, targets.rowwise() - map.output_mean.transpose()).weights(map.lambda);
  if (choice.neighbours > 0) {  // stored even at weight 0: the out-of-calibration fallback may use them
    map.neighbours = choice.neighbours;
    map.neighbour_weight = choice.neighbour_weight;
    map.calibration_z = s.z;
    map.calibration_targets = targets;
    map.index_neighbours();
  }
  double largest = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) largest = std::max(largest, map.distance(inputs.row(i).transpose()));
  map.distance_limit = 1.5 * largest;
  return map;
}

}  // namespace rehab
