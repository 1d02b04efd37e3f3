#include "rehab/core/kmeans.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

TEST(KMeans, RecoversPlantedClusters) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.5);
  Eigen::MatrixXd centres(3, 8);
  centres.row(0).setConstant(0.0);
  centres.row(1).setConstant(10.0);
  centres.row(2) << 0, 10, 0, 10, 0, 10, 0, 10;
  Eigen::MatrixXd pts(90, 8);
  for (int i = 0; i < 90; ++i)
    for (int d = 0; d < 8; ++d) pts(i, d) = centres(i % 3, d) + noise(rng);
  KMeansParams p;
  p.clusters = 3;
  const KMeansResult r = kmeans(pts, p);
  EXPECT_TRUE(r.warning.empty());
  // Points planted together share a label, and the three labels differ.
  std::set<int> labels;
  for (int c = 0; c < 3; ++c) {
    for (int i = c; i < 90; i += 3) EXPECT_EQ(r.labels[i], r.labels[c]);
    labels.insert(r.labels[c]);
  }
  EXPECT_EQ(labels.size(), 3u);
  for (int c = 0; c < 3; ++c) EXPECT_LT((r.centroids.row(r.labels[c]) - centres.row(c)).norm(), 0.5);
  EXPECT_EQ(r.sizes, std::vector<int>({30, 30, 30}));
}

TEST(KMeans, SameSeedSameResult) {
  const Eigen::MatrixXd pts = Eigen::MatrixXd::Random(60, 8);
  const KMeansResult a = kmeans(pts, KMeansParams{});
  const KMeansResult b = kmeans(pts, KMeansParams{});
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.centroids, b.centroids);
}

TEST(KMeans, ReducesKWithAWarningWhenPointsAreFew) {
  const KMeansResult r = kmeans(Eigen::MatrixXd::Random(10, 8), KMeansParams{});  // k = 9 wanted
  EXPECT_EQ(r.centroids.rows(), 5);
  EXPECT_NE(r.warning.find("reduced to 5"), std::string::npos) << r.warning;
}

TEST(KMeans, BadInputIsAnError) {
  EXPECT_THROW(kmeans(Eigen::MatrixXd::Random(1, 8), KMeansParams{}), InputError);
  Eigen::MatrixXd pts = Eigen::MatrixXd::Random(20, 8);
  pts(3, 3) = std::nan("");
  EXPECT_THROW(kmeans(pts, KMeansParams{}), InputError);
}

}  // namespace
}  // namespace rehab
