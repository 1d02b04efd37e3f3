#include "rehab/core/linear_map.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab {

LinearMap fit_linear_map(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, int min_rows) {
  require(X.cols() == 4 && Y.cols() == 4 && X.rows() == Y.rows(),
          "least squares: X and Y must both be cycles x 4 with the same number of cycles");
  const auto m = X.rows();
  require(m >= min_rows, "least squares: " + std::to_string(m) + " usable cycles, at least " +
                             std::to_string(min_rows) + " are needed to identify T (4x4) and b");
  require(X.allFinite() && Y.allFinite(), "least squares: features must be finite");

  Eigen::MatrixXd phi(m, 5);
  phi.leftCols(4) = X;
  phi.col(4).setOnes();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(phi);
  if (qr.rank() < 5) {
    std::string flat;
    static const char* kNames[4] = {"shoulder trough", "shoulder peak", "elbow trough", "elbow peak"};
    for (int c = 0; c < 4; ++c) {
      const double range = X.col(c).maxCoeff() - X.col(c).minCoeff();
      flat += std::string(flat.empty() ? "" : ", ") + kNames[c] + " range " + std::to_string(range) + " deg";
    }
    throw InputError("least squares: [X 1] has rank " + std::to_string(qr.rank()) +
                     " < 5, the arm features do not vary independently over these cycles (" + flat + ")");
  }
  const Eigen::MatrixXd theta = qr.solve(Y);  // 5 x 4: rows t_j^T stacked, last row b^T
  LinearMap map;
  map.T = theta.topRows(4).transpose();
  map.b = theta.row(4).transpose();
  map.cycles = static_cast<int>(m);

  const Eigen::MatrixXd residual = Y - phi * theta;  // y - (T x + b)
  map.residual_mean = residual.colwise().mean().transpose();
  for (int j = 0; j < 4; ++j) {
    const double ss = (residual.col(j).array() - map.residual_mean[j]).square().sum();
    map.residual_std[j] = m > 1 ? std::sqrt(ss / static_cast<double>(m - 1)) : 0.0;
  }
  // Column-scaled condition number: invariant to units, says how well the data pin T and b down.
  Eigen::MatrixXd scaled = phi;
  for (int c = 0; c < 5; ++c) scaled.col(c) /= scaled.col(c).norm();
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(scaled).singularValues();
  map.condition_number = sv[0] / sv[sv.size() - 1];
  return map;
}

}  // namespace rehab
