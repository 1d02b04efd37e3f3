// The neighbour index returns exactly what a full scan returns (the same rows, distances and order, ties by
// the lower row): on random points, on clusters like the calibration's perturbed cycles, and on duplicated
// rows, where pruning at a distance equal to the k-th one would lose a tie.
#include "rehab/core/neighbour_index.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

// Every row's distance, fully sorted: the definition nearest_by_scan and the index must both meet.
std::vector<Neighbour> sorted_all(const Eigen::MatrixXd& points, const Eigen::VectorXd& query, int k) {
  std::vector<Neighbour> all;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::VectorXd row = points.row(i).transpose();
    all.push_back({squared_distance(row.data(), query.data(), points.cols()), i});
  }
  std::sort(all.begin(), all.end());
  all.resize(static_cast<std::size_t>(std::clamp<Eigen::Index>(k, 1, points.rows())));
  return all;
}

void expect_exact(const Eigen::MatrixXd& points, const std::vector<Eigen::VectorXd>& queries) {
  const NeighbourIndex index(points);
  ASSERT_EQ(index.size(), points.rows());
  ASSERT_EQ(index.dims(), points.cols());
  std::vector<Neighbour> found;
  for (const Eigen::VectorXd& q : queries)
    for (int k : {1, 2, 3, 8, 16, 32, 1000000}) {
      const std::vector<Neighbour> expected = sorted_all(points, q, k);
      index.nearest(q, k, found);
      ASSERT_EQ(found, expected) << "k " << k;
      ASSERT_EQ(nearest_by_scan(points, q, k), expected) << "k " << k;
    }
}

std::vector<Eigen::VectorXd> queries_of(const Eigen::MatrixXd& points, int random, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.5);
  std::vector<Eigen::VectorXd> q;
  for (int i = 0; i < random; ++i) {
    Eigen::VectorXd v(points.cols());
    for (Eigen::Index j = 0; j < v.size(); ++j) v[j] = g(rng);
    q.push_back(v);
  }
  for (Eigen::Index i = 0; i < points.rows(); i += std::max<Eigen::Index>(1, points.rows() / 25))
    q.push_back(points.row(i).transpose());  // a query on a row: distance 0
  return q;
}

TEST(NeighbourIndex, RandomPointsGiveTheScansNeighbours) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const auto& [rows, dims] :
       {std::pair{1, 3}, std::pair{5, 2}, std::pair{300, 20}, std::pair{3000, 21}}) {
    Eigen::MatrixXd p(rows, dims);
    for (Eigen::Index i = 0; i < p.size(); ++i) p.data()[i] = g(rng);
    expect_exact(p, queries_of(p, 30, 11));
  }
}

TEST(NeighbourIndex, ClusteredPointsGiveTheScansNeighbours) {
  // 40 centres, 100 small perturbations of each: the shape of a population of perturbed real cycles.
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd centres(40, 20), p(4000, 20);
  for (Eigen::Index i = 0; i < centres.size(); ++i) centres.data()[i] = g(rng);
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    for (Eigen::Index j = 0; j < p.cols(); ++j) p(i, j) = centres(i % 40, j) + 0.05 * g(rng);
  expect_exact(p, queries_of(p, 30, 5));
}

TEST(NeighbourIndex, DuplicatedRowsTieByTheLowerRow) {
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> pick(0, 9);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd distinct(10, 6);
  for (Eigen::Index i = 0; i < distinct.size(); ++i) distinct.data()[i] = g(rng);
  // 500 rows that are copies of only 10 points: every k-th distance is shared by dozens of rows.
  Eigen::MatrixXd p(500, 6);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) = distinct.row(pick(rng));
  expect_exact(p, queries_of(p, 20, 1));
  // All rows equal: one leaf that cannot be cut.
  expect_exact(Eigen::MatrixXd::Constant(200, 4, 2.5),
               queries_of(Eigen::MatrixXd::Constant(200, 4, 2.5), 5, 2));
  // Points on a grid, queries at equal distance from several of them.
  Eigen::MatrixXd grid(121, 2);
  for (int i = 0; i < 121; ++i) grid.row(i) << i % 11, i / 11;
  std::vector<Eigen::VectorXd> between;
  for (double x : {0.5, 3.0, 5.5})
    for (double y : {0.5, 5.0, 10.5}) between.push_back(Eigen::Vector2d(x, y));
  expect_exact(grid, between);
}

TEST(NeighbourIndex, RefusesWhatItCannotSearch) {
  EXPECT_THROW(NeighbourIndex(Eigen::MatrixXd(0, 3)), InputError);
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(4, 3);
  p(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(NeighbourIndex{p}, InputError);
  const NeighbourIndex index(Eigen::MatrixXd::Zero(4, 3));
  std::vector<Neighbour> out;
  EXPECT_THROW(index.nearest(Eigen::VectorXd::Zero(2), 1, out), InputError);
  EXPECT_THROW(nearest_by_scan(Eigen::MatrixXd::Zero(4, 3), Eigen::VectorXd::Zero(2), 1), InputError);
}

}  // namespace
}  // namespace rehab
