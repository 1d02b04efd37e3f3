// Exact k-nearest-neighbour search over the rows of a matrix (the whole-cycle map's standardised arm
// inputs: about 20 dimensions, up to 10^5 rows). A ball tree: each node holds the centroid of its rows and
// the radius around it; a query visits the nearer child first and skips every node whose ball lies farther
// than the k-th nearest row found so far. In 20 dimensions a k-d tree's axis-aligned cuts prune little; a
// ball bounds a cluster of similar cycles in every direction at once. Leaves end their distance sums early
// once past the k-th distance.
//
// The answer is exactly a full scan's: the same distances (squared_distance, one fixed summation order),
// the same order (nearer first, ties by the lower row), so the cross-validation and the mapper give the
// same numbers with or without the index. Pruning keeps a relative margin far above rounding, so a row at
// exactly the k-th distance is never skipped.
//
//   rehab::NeighbourIndex index(z);                          // rows of z are points; O(n log n)
//   std::vector<rehab::Neighbour> near;
//   index.nearest(query, 16, near);                          // the 16 nearest rows, nearest first
//   assert(near == rehab::nearest_by_scan(z, query, 16));
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rehab {

struct Neighbour {
  double d2 = 0.0;  // squared distance to the query
  Eigen::Index row = 0;
  // The search order: nearer first, ties by the lower row.
  bool operator<(const Neighbour& o) const { return d2 < o.d2 || (d2 == o.d2 && row < o.row); }
  bool operator==(const Neighbour& o) const { return d2 == o.d2 && row == o.row; }
};

// Sum over j of (a[j] - b[j])^2 in the order j = 0, 1, ...: the one distance both searches use.
inline double squared_distance(const double* a, const double* b, Eigen::Index dims) {
  double s = 0.0;
  for (Eigen::Index j = 0; j < dims; ++j) {
    const double d = a[j] - b[j];
    s += d * d;
  }
  return s;
}

// The k nearest rows of `points` to `query` (k clamped to [1, rows]) by a full scan, nearest first: the
// reference NeighbourIndex matches. Requires rows >= 1 and query.size() == cols.
std::vector<Neighbour> nearest_by_scan(const Eigen::MatrixXd& points, const Eigen::VectorXd& query, int k);

class NeighbourIndex final {
 public:
  // Rows of `points` are the points (copied; the index does not refer to the matrix). Requires rows >= 1.
  explicit NeighbourIndex(const Eigen::MatrixXd& points);

  Eigen::Index size() const { return rows_; }
  Eigen::Index dims() const { return dims_; }

  // The k nearest rows to `query` (k clamped to [1, size()]), nearest first, into `out` (its storage is
  // reused). Requires query.size() == dims().
  void nearest(const Eigen::VectorXd& query, int k, std::vector<Neighbour>& out) const;

 private:
  struct Node {
    Eigen::Index begin = 0, end = 0;  // its rows: order_[begin, end)
    int left = -1, right = -1;        // children; -1 in a leaf
    double radius = 0.0;              // every row of the node lies within it of the centre
  };
  int build(Eigen::Index begin, Eigen::Index end);
  const double* point(Eigen::Index slot) const { return points_.data() + slot * dims_; }
  const double* centre(int node) const { return centres_.data() + static_cast<Eigen::Index>(node) * dims_; }

  Eigen::Index rows_ = 0, dims_ = 0;
  std::vector<double> points_;       // row-major, in tree order (slot s holds row order_[s])
  std::vector<Eigen::Index> order_;  // slot -> row of the matrix given
  std::vector<Node> nodes_;
  std::vector<double> centres_;  // node-major, dims_ per node
};

}  // namespace rehab
