#include "rehab/core/whole_cycle.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/core/fourier.hpp"

namespace rehab {

Eigen::VectorXd whole_cycle_inputs(const Eigen::VectorXd& shoulder_curve, const Eigen::VectorXd& elbow_curve,
                                   double duration_s, int arm_order) {
  const Eigen::VectorXd s = FourierSeries::fit(shoulder_curve, arm_order).coefficients();
  const Eigen::VectorXd e = FourierSeries::fit(elbow_curve, arm_order).coefficients();
  Eigen::VectorXd u(s.size() + e.size() + 1);
  u << s, e, duration_s;
  return u;
}

Eigen::VectorXd WholeCycleMap::predict(const Eigen::VectorXd& inputs) const {
  const Eigen::VectorXd clamped = inputs.cwiseMax(input_min).cwiseMin(input_max);
  const Eigen::VectorXd z = (clamped - input_mean).cwiseQuotient(input_scale);
  return output_mean + weights.transpose() * z;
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
                              const std::vector<int>& groups, int folds, int arm_order) {
  const Eigen::Index m = inputs.rows();
  require(m >= 4 && targets.rows() == m && static_cast<Eigen::Index>(groups.size()) == m,
          "whole-cycle mapping: need at least 4 cycles with inputs, targets and groups of equal length");
  require(inputs.allFinite() && targets.allFinite(),
          "whole-cycle mapping: inputs and targets must be finite");
  const Eigen::VectorXd w = parseval_weights(targets.cols());

  // Folds by trial (never split one), or by cycle when there are fewer trials than folds.
  std::map<int, int> group_index;
  for (int g : groups) group_index.emplace(g, static_cast<int>(group_index.size()));
  const bool by_trial = static_cast<int>(group_index.size()) >= folds;
  std::vector<int> fold_of(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < m; ++i)
    fold_of[i] = (by_trial ? group_index[groups[i]] : static_cast<int>(i)) % folds;

  std::vector<double> grid;
  for (int e = -12; e <= 16; ++e) grid.push_back(std::pow(10.0, e / 4.0));  // 1e-3 .. 1e4
  std::vector<double> sse(grid.size(), 0.0);
  for (int f = 0; f < folds; ++f) {
    std::vector<Eigen::Index> train, test;
    for (Eigen::Index i = 0; i < m; ++i) (fold_of[i] == f ? test : train).push_back(i);
    if (test.empty() || train.size() < 2) continue;
    const Standardised s = standardise(rows(inputs, train));
    const Eigen::MatrixXd ytr = rows(targets, train);
    const Eigen::VectorXd ymean = ytr.colwise().mean().transpose();
    const RidgePath path(s.z, ytr.rowwise() - ymean.transpose());
    const Eigen::MatrixXd zte =
        (rows(inputs, test).rowwise() - s.mean.transpose()).array().rowwise() / s.scale.transpose().array();
    const Eigen::MatrixXd yte = rows(targets, test).rowwise() - ymean.transpose();
    for (std::size_t l = 0; l < grid.size(); ++l) {
      const Eigen::MatrixXd err = yte - zte * path.weights(grid[l]);
      sse[l] += (err.array().square().rowwise() * w.transpose().array()).sum();
    }
  }
  const auto best = static_cast<std::size_t>(std::min_element(sse.begin(), sse.end()) - sse.begin());

  WholeCycleMap map;
  map.arm_order = arm_order;
  const Standardised s = standardise(inputs);
  map.input_mean = s.mean;
  map.input_scale = s.scale;
  map.input_min = inputs.colwise().minCoeff().transpose();
  map.input_max = inputs.colwise().maxCoeff().transpose();
  map.output_mean = targets.colwise().mean().transpose();
  map.lambda = grid[best];
  map.cv_rmse_deg = std::sqrt(sse[best] / static_cast<double>(m));
  map.weights = RidgePath(s.z, targets.rowwise() - map.output_mean.transpose()).weights(map.lambda);
  double largest = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) largest = std::max(largest, map.distance(inputs.row(i).transpose()));
  map.distance_limit = 1.5 * largest;
  return map;
}

}  // namespace rehab
