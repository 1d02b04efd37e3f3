// The whole-cycle map's neighbour blend: chosen by grouped cross-validation, kept out where the ridge is
// right, taken where the arm-to-leg relation is not linear.
#include "rehab/core/whole_cycle.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

// Rows: 4 shape inputs in [-1, 1] and a duration near 1 s; targets: two "joints" of 3 columns each.
struct Data {
  Eigen::MatrixXd inputs, targets;
  std::vector<int> groups;
};

template <typename F>
Data planted(int rows, int groups, unsigned seed, F&& target_of) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  Data d{Eigen::MatrixXd(rows, 5), Eigen::MatrixXd(rows, 6), {}};
  for (int i = 0; i < rows; ++i) {
    for (int c = 0; c < 4; ++c) d.inputs(i, c) = u(rng);
    d.inputs(i, 4) = 1.0 + 0.1 * u(rng);
    const Eigen::VectorXd y = target_of(Eigen::VectorXd(d.inputs.row(i).transpose()));
    for (int c = 0; c < 6; ++c) d.targets(i, c) = y[c] + noise(rng);
    d.groups.push_back(i % groups);
  }
  return d;
}

double rmse_on(const WholeCycleMap& map, const Data& d) {
  double ss = 0.0;
  for (Eigen::Index i = 0; i < d.inputs.rows(); ++i)
    ss += (map.predict(d.inputs.row(i).transpose()) - d.targets.row(i).transpose()).squaredNorm();
  return std::sqrt(ss / static_cast<double>(d.targets.size()));
}

Eigen::VectorXd linear_target(const Eigen::VectorXd& x) {
  Eigen::VectorXd y(6);
  y << 3.0 * x[0] - x[1], 2.0 * x[2], x[3] + x[0], -x[1], 4.0 * x[3], x[2] - x[0];
  return y;
}

Eigen::VectorXd folded_target(const Eigen::VectorXd& x) {  // even in every input: no linear trend at all
  Eigen::VectorXd y(6);
  y << 5.0 * std::abs(x[0]), 4.0 * x[1] * x[1], 3.0 * std::abs(x[2]), 5.0 * std::abs(x[1]), 2.0 * x[3] * x[3],
      4.0 * std::abs(x[0] * x[2]);
  return y;
}

TEST(WholeCycleMap, NeighboursStayOutWhereTheRelationIsLinear) {
  const Data train = planted(240, 24, 1, linear_target), test = planted(100, 10, 2, linear_target);
  const WholeCycleMap map = fit_whole_cycle(train.inputs, train.targets, train.groups, 5, 4, 16);
  EXPECT_TRUE(map.has_neighbours());
  EXPECT_LE(map.neighbour_weight, 0.1);
  EXPECT_LT(rmse_on(map, test), 0.1);  // about the noise
}

TEST(WholeCycleMap, NeighboursAreTakenWhereTheRelationIsNotLinear) {
  const Data train = planted(400, 40, 3, folded_target), test = planted(100, 10, 4, folded_target);
  const WholeCycleMap ridge = fit_whole_cycle(train.inputs, train.targets, train.groups, 5, 4, 0);
  const WholeCycleMap blend = fit_whole_cycle(train.inputs, train.targets, train.groups, 5, 4, 16);
  EXPECT_FALSE(ridge.has_neighbours());
  EXPECT_EQ(ridge.neighbour_weight, 0.0);
  EXPECT_GE(blend.neighbour_weight, 0.5);
  EXPECT_LT(blend.cv_rmse_deg, ridge.cv_rmse_deg);
  EXPECT_LT(rmse_on(blend, test), 0.7 * rmse_on(ridge, test));
}

TEST(WholeCycleMap, FitAtAChoiceIsTheCrossValidatedFitWithoutItsCrossValidation) {
  const Data train = planted(400, 40, 3, folded_target), test = planted(50, 10, 4, folded_target);
  for (int max_neighbours : {0, 16}) {
    const WholeCycleMap cv = fit_whole_cycle(train.inputs, train.targets, train.groups, 5, 4, max_neighbours);
    const WholeCycleMap at = fit_whole_cycle_at(train.inputs, train.targets, 4, choice_of(cv));
    EXPECT_EQ(at.lambda, cv.lambda);
    EXPECT_EQ(at.neighbours, cv.neighbours);
    EXPECT_EQ(at.neighbour_weight, cv.neighbour_weight);
    EXPECT_EQ(at.has_neighbours(), max_neighbours > 0);
    EXPECT_EQ(at.weights, cv.weights);
    EXPECT_EQ(at.distance_limit, cv.distance_limit);
    EXPECT_EQ(at.cv_rmse_deg, 0.0);  // not cross-validated
    for (Eigen::Index i = 0; i < test.inputs.rows(); ++i)
      EXPECT_EQ(at.predict(test.inputs.row(i).transpose()), cv.predict(test.inputs.row(i).transpose()));
  }
  EXPECT_THROW(fit_whole_cycle_at(train.inputs.topRows(3), train.targets.topRows(3), 4, {}), InputError);
}

TEST(WholeCycleMap, NearestMeanIsInverseDistanceWeighted) {
  Eigen::MatrixXd z(3, 2), y(3, 2);
  z << 0, 0, 1, 0, 3, 0;
  y << 10, 0, 20, 2, 90, 9;
  const Eigen::Vector2d at_first(0, 0), between(0.25, 0);
  EXPECT_NEAR(nearest_mean(z, y, at_first, 2)[0], 10.0, 1e-6);  // an exact match dominates
  // distances 0.25 and 0.75: weights 4 and 4/3, so (4 * 10 + 4/3 * 20) / (16/3) = 12.5
  EXPECT_NEAR(nearest_mean(z, y, between, 2)[0], 12.5, 1e-12);
  EXPECT_NEAR(nearest_mean(z, y, between, 1)[1], 0.0, 1e-12);
  EXPECT_NEAR(nearest_mean(z, y, between, 99)[0], nearest_mean(z, y, between, 3)[0], 1e-12);  // k clamped
}

// The cross-validation's one-scan form gives, for every k, what a scan per k gives (a brute-force mean of
// the k nearest, written out here independently).
TEST(WholeCycleMap, NearestMeansForSeveralKEqualOneScanPerK) {
  const Eigen::MatrixXd z = Eigen::MatrixXd::Random(200, 5), y = Eigen::MatrixXd::Random(200, 3);
  const std::vector<int> ks{1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 500};
  for (int q = 0; q < 20; ++q) {
    const Eigen::VectorXd query = Eigen::VectorXd::Random(5);
    const Eigen::MatrixXd means = nearest_means(z, y, query, ks);
    std::vector<std::pair<double, int>> by_distance;
    for (int i = 0; i < 200; ++i) by_distance.emplace_back((z.row(i).transpose() - query).norm(), i);
    std::sort(by_distance.begin(), by_distance.end());
    for (std::size_t r = 0; r < ks.size(); ++r) {
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(3);
      double total = 0.0;
      for (int j = 0; j < std::min(ks[r], 200); ++j) {
        sum += y.row(by_distance[j].second).transpose() / by_distance[j].first;
        total += 1.0 / by_distance[j].first;
      }
      EXPECT_LT((means.row(static_cast<Eigen::Index>(r)).transpose() - sum / total).norm(), 1e-12) << ks[r];
      EXPECT_LT((nearest_mean(z, y, query, ks[r]) - sum / total).norm(), 1e-12) << ks[r];
    }
  }
  EXPECT_THROW(nearest_means(z, y, Eigen::VectorXd::Zero(5), {}), InputError);
  EXPECT_THROW(nearest_means(z, y, Eigen::VectorXd::Zero(5), {4, 2}), InputError);
}

TEST(WholeCycleInputs, RangeNormalisedHarmonicsIgnoreTheSwingSize) {
  Eigen::VectorXd shoulder(100), elbow(100);
  for (int j = 0; j < 100; ++j) {
    const double t = 2.0 * M_PI * j / 100.0;
    shoulder[j] = 10.0 + 20.0 * std::sin(t) + 3.0 * std::cos(2.0 * t);
    elbow[j] = 40.0 + 15.0 * std::sin(t + 0.5);
  }
  const Eigen::VectorXd wider = (shoulder.array() - 10.0) * 2.0 + 10.0;  // twice the swing, same mean
  const Eigen::VectorXd raw = whole_cycle_inputs(shoulder, elbow, 1.1, 4, false);
  const Eigen::VectorXd a = whole_cycle_inputs(shoulder, elbow, 1.1, 4, true);
  const Eigen::VectorXd b = whole_cycle_inputs(wider, elbow, 1.1, 4, true);
  EXPECT_EQ(raw.size(), whole_cycle_input_count(4, false));
  ASSERT_EQ(a.size(), whole_cycle_input_count(4, true));
  EXPECT_NEAR(a[0], 10.0, 1e-9);                                               // the mean level stays
  EXPECT_LT((a.segment(1, 8) - b.segment(1, 8)).cwiseAbs().maxCoeff(), 1e-9);  // shoulder harmonics
  EXPECT_NEAR(b[18] / a[18], 2.0, 1e-9);  // the shoulder range is an input of its own
  EXPECT_EQ(a[19], b[19]);                // elbow range
  EXPECT_EQ(a[20], 1.1);                  // the duration stays last
}

}  // namespace
}  // namespace rehab
