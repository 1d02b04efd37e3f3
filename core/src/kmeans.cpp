#include "rehab/core/kmeans.hpp"

#include <limits>
#include <random>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab {

namespace {

struct Run {
  Eigen::MatrixXd centroids;
  std::vector<int> labels;
  double inertia = std::numeric_limits<double>::infinity();
};

// k-means++ seeding: each next centre drawn with probability proportional to squared distance.
Eigen::MatrixXd seed_plus_plus(const Eigen::MatrixXd& pts, int k, std::mt19937_64& rng) {
  const auto n = pts.rows();
  Eigen::MatrixXd c(k, pts.cols());
  std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
  c.row(0) = pts.row(pick(rng));
  Eigen::VectorXd d2 = (pts.rowwise() - c.row(0)).rowwise().squaredNorm();
  for (int j = 1; j < k; ++j) {
    const double total = d2.sum();
    Eigen::Index chosen = 0;
    if (total <= 0.0) {
      chosen = pick(rng);  // all points coincide with a centre: any choice is as good
    } else {
      double r = std::uniform_real_distribution<double>(0.0, total)(rng);
      for (chosen = 0; chosen < n - 1; ++chosen) {
        r -= d2[chosen];
        if (r <= 0.0) break;
      }
    }
    c.row(j) = pts.row(chosen);
    d2 = d2.cwiseMin((pts.rowwise() - c.row(j)).rowwise().squaredNorm());
  }
  return c;
}

Run lloyd(const Eigen::MatrixXd& pts, Eigen::MatrixXd centroids, int max_iterations) {
  const auto n = pts.rows();
  const auto k = centroids.rows();
  Run run;
  run.labels.assign(static_cast<std::size_t>(n), -1);
  for (int it = 0; it < max_iterations; ++it) {
    bool changed = false;
    Eigen::VectorXd best_d2(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best = 0;
      best_d2[i] = (centroids.rowwise() - pts.row(i)).rowwise().squaredNorm().minCoeff(&best);
      if (run.labels[i] != static_cast<int>(best)) {
        run.labels[i] = static_cast<int>(best);
        changed = true;
      }
    }
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, pts.cols());
    std::vector<int> counts(static_cast<std::size_t>(k), 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      sums.row(run.labels[i]) += pts.row(i);
      ++counts[run.labels[i]];
    }
    for (Eigen::Index c = 0; c < k; ++c) {
      if (counts[c] > 0) {
        centroids.row(c) = sums.row(c) / counts[c];
      } else {
        // An empty cluster takes the point farthest from its centre, so k clusters stay k.
        Eigen::Index far = 0;
        best_d2.maxCoeff(&far);
        centroids.row(c) = pts.row(far);
        best_d2[far] = 0.0;
        changed = true;
      }
    }
    if (!changed) break;
  }
  run.inertia = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    run.inertia += (pts.row(i) - centroids.row(run.labels[i])).squaredNorm();
  run.centroids = std::move(centroids);
  return run;
}

}  // namespace

KMeansResult kmeans(const Eigen::MatrixXd& points, const KMeansParams& params) {
  require(points.rows() >= 2, "k-means: need at least 2 points, got " + std::to_string(points.rows()));
  require(points.allFinite(), "k-means: points must be finite");
  KMeansResult result;
  int k = params.clusters;
  if (points.rows() < 2 * k) {
    const int reduced = std::max(1, static_cast<int>(points.rows() / 2));
    result.warning = "k-means: only " + std::to_string(points.rows()) + " cycles for " + std::to_string(k) +
                     " clusters; k reduced to " + std::to_string(reduced);
    k = reduced;
  }
  std::mt19937_64 rng(params.seed);
  Run best;
  for (int r = 0; r < params.restarts; ++r) {
    Run run = lloyd(points, seed_plus_plus(points, k, rng), params.max_iterations);
    if (run.inertia < best.inertia) best = std::move(run);
  }
  result.centroids = std::move(best.centroids);
  result.labels = std::move(best.labels);
  result.inertia = best.inertia;
  result.sizes.assign(static_cast<std::size_t>(k), 0);
  for (int label : result.labels) ++result.sizes[label];
  return result;
}

}  // namespace rehab
