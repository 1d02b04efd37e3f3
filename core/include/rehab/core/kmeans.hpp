// k-means (Lloyd) with k-means++ seeding, fixed seed and restarts: the same data give the same clusters.
//
//   auto r = rehab::kmeans(Z, {.clusters = 9});   // Z: one point per row
//   r.labels[i], r.centroids.row(c), r.inertia
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rehab/core/params.hpp"

namespace rehab {

struct KMeansResult {
  Eigen::MatrixXd centroids;  // clusters x dims
  std::vector<int> labels;    // per point
  std::vector<int> sizes;     // per cluster
  double inertia = 0.0;       // sum of squared distances to the assigned centroid
  std::string warning;        // set when k was reduced for lack of points
};

// k is reduced to floor(points / 2) (with `warning` set) when there are fewer than 2 k points.
// Throws InputError for fewer than 2 points or non-finite data.
KMeansResult kmeans(const Eigen::MatrixXd& points, const KMeansParams& params);

}  // namespace rehab
