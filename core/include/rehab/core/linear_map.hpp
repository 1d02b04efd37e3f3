// The paper's linear mapping y = T x + b, identified by least squares (QR with column pivoting on
// Phi = [X 1], never the normal equations, whose condition is the square of Phi's).
//
//   rehab::LinearMap m = rehab::fit_linear_map(X, Y);   // X, Y: one cycle per row, 4 columns each
//   Eigen::Vector4d y = m.apply(x);
#pragma once

#include <Eigen/Core>

namespace rehab {

struct LinearMap {
  Eigen::Matrix4d T = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  // Table I: residuals y - (T x + b) over the fitted cycles.
  Eigen::Vector4d residual_mean = Eigen::Vector4d::Zero();
  Eigen::Vector4d residual_std = Eigen::Vector4d::Zero();  // sample standard deviation (n - 1)
  double condition_number = 0.0;  // 2-norm condition of Phi with its columns scaled to unit norm
  int cycles = 0;

  Eigen::Vector4d apply(const Eigen::Vector4d& x) const { return T * x + b; }
};

// Throws InputError when there are fewer than `min_rows` rows or Phi is rank deficient (names the rank and
// which arm features do not vary).
LinearMap fit_linear_map(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, int min_rows);

}  // namespace rehab
