#include "rehab/core/linear_map.hpp"

#include <gtest/gtest.h>

#include <random>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

TEST(LinearMap, RecoversPlantedTAndB) {
  Eigen::Matrix4d T;
  T << 0.0946, -0.1917, 1.6623, -0.0483, -0.0151, -0.1066, 1.3587, 0.0959, 0.2514, -0.1003, -1.5821, 0.2368,
      0.0907, -0.1945, -1.0221, -0.0946;                        // the paper's eq. (5)
  const Eigen::Vector4d b(3.0487, 40.2068, -3.3855, -89.9575);  // eq. (6)
  std::mt19937 rng(3);
  std::normal_distribution<double> feat(0.0, 10.0), noise(0.0, 0.01);
  const int m = 200;
  Eigen::MatrixXd X(m, 4), Y(m, 4);
  for (int i = 0; i < m; ++i) {
    for (int c = 0; c < 4; ++c) X(i, c) = feat(rng);
    const Eigen::Vector4d y = T * X.row(i).transpose() + b;
    for (int c = 0; c < 4; ++c) Y(i, c) = y[c] + noise(rng);
  }
  const LinearMap map = fit_linear_map(X, Y, 10);
  EXPECT_LT((map.T - T).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_LT((map.b - b).cwiseAbs().maxCoeff(), 5e-3);        // ~3 standard errors of the intercept
  EXPECT_LT(map.residual_mean.cwiseAbs().maxCoeff(), 1e-9);  // least squares with intercept: zero mean
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(map.residual_std[c], 0.01, 0.003);
  EXPECT_LT(map.condition_number, 5.0);
  EXPECT_EQ(map.cycles, m);
}

TEST(LinearMap, RankDeficientArmFeaturesAreAnErrorNamingThem) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Random(30, 4);
  X.col(2).setConstant(35.0);  // the elbow trough never changes
  const Eigen::MatrixXd Y = Eigen::MatrixXd::Random(30, 4);
  try {
    fit_linear_map(X, Y, 10);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rank"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("elbow trough range 0"), std::string::npos) << e.what();
  }
}

TEST(LinearMap, TooFewCyclesIsAnError) {
  EXPECT_THROW(fit_linear_map(Eigen::MatrixXd::Random(8, 4), Eigen::MatrixXd::Random(8, 4), 10), InputError);
}

}  // namespace
}  // namespace rehab
