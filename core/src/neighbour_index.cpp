#include "rehab/core/neighbour_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab {

namespace {

// Rows per leaf: below it a scan of the rows costs less than the balls' distances.
constexpr Eigen::Index kLeafRows = 8;

// A node is skipped only when its ball is farther than the k-th distance by this fraction of the distances
// involved: orders of magnitude above the rounding of a 20-term sum, so no row at (or tied with) the k-th
// distance is ever skipped, and far too small to cost pruning.
constexpr double kPruneMargin = 1e-9;

std::size_t clamped_k(int k, Eigen::Index rows) {
  return static_cast<std::size_t>(std::clamp<Eigen::Index>(k, 1, rows));
}

}  // namespace

std::vector<Neighbour> nearest_by_scan(const Eigen::MatrixXd& points, const Eigen::VectorXd& query, int k) {
  require(points.rows() >= 1 && query.size() == points.cols(),
          "nearest_by_scan: need at least one point and a query of " + std::to_string(points.cols()) +
              " values, got " + std::to_string(points.rows()) + " points and " +
              std::to_string(query.size()));
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = points;
  std::vector<Neighbour> all(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    all[static_cast<std::size_t>(i)] = {squared_distance(rows.row(i).data(), query.data(), points.cols()), i};
  const std::size_t count = clamped_k(k, points.rows());
  std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(count), all.end());
  all.resize(count);
  return all;
}

NeighbourIndex::NeighbourIndex(const Eigen::MatrixXd& points) : rows_(points.rows()), dims_(points.cols()) {
  require(rows_ >= 1, "neighbour index: no points");
  require(points.allFinite(), "neighbour index: points must be finite");
  points_.resize(static_cast<std::size_t>(rows_ * dims_));
  for (Eigen::Index i = 0; i < rows_; ++i)
    for (Eigen::Index j = 0; j < dims_; ++j) points_[static_cast<std::size_t>(i * dims_ + j)] = points(i, j);
  order_.resize(static_cast<std::size_t>(rows_));
  for (Eigen::Index i = 0; i < rows_; ++i) order_[static_cast<std::size_t>(i)] = i;
  build(0, rows_);  // reorders order_; points_ is still by row
  std::vector<double> by_slot(points_.size());
  for (Eigen::Index s = 0; s < rows_; ++s)
    std::copy_n(points_.data() + order_[static_cast<std::size_t>(s)] * dims_, dims_,
                by_slot.data() + s * dims_);
  points_ = std::move(by_slot);
}

int NeighbourIndex::build(Eigen::Index begin, Eigen::Index end) {
  // Called before points_ is put in tree order: a row's values are at points_[row * dims_].
  const auto row_values = [&](Eigen::Index slot) { return points_.data() + order_[slot] * dims_; };
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{begin, end, -1, -1, 0.0});
  centres_.resize(centres_.size() + static_cast<std::size_t>(dims_), 0.0);
  double* centre = centres_.data() + static_cast<Eigen::Index>(id) * dims_;
  for (Eigen::Index s = begin; s < end; ++s)
    for (Eigen::Index j = 0; j < dims_; ++j) centre[j] += row_values(s)[j];
  for (Eigen::Index j = 0; j < dims_; ++j) centre[j] /= static_cast<double>(end - begin);
  double radius = 0.0;
  for (Eigen::Index s = begin; s < end; ++s)
    radius = std::max(radius, std::sqrt(squared_distance(row_values(s), centre, dims_)));
  nodes_[static_cast<std::size_t>(id)].radius = radius;
  if (end - begin <= kLeafRows) return id;

  // Cut at the median of the coordinate that spreads most; a node of identical rows stays a leaf.
  Eigen::Index cut_dim = 0;
  double widest = 0.0;
  for (Eigen::Index j = 0; j < dims_; ++j) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (Eigen::Index s = begin; s < end; ++s) {
      lo = std::min(lo, row_values(s)[j]);
      hi = std::max(hi, row_values(s)[j]);
    }
    if (hi - lo > widest) widest = hi - lo, cut_dim = j;
  }
  if (widest <= 0.0) return id;
  const Eigen::Index mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](Eigen::Index a, Eigen::Index b) {
                     const double va = points_[static_cast<std::size_t>(a * dims_ + cut_dim)];
                     const double vb = points_[static_cast<std::size_t>(b * dims_ + cut_dim)];
                     return va < vb || (va == vb && a < b);
                   });
  const int left = build(begin, mid);
  const int right = build(mid, end);
  nodes_[static_cast<std::size_t>(id)].left = left;
  nodes_[static_cast<std::size_t>(id)].right = right;
  return id;
}

void NeighbourIndex::nearest(const Eigen::VectorXd& query, int k, std::vector<Neighbour>& out) const {
  require(query.size() == dims_, "neighbour index: a query of " + std::to_string(query.size()) +
                                     " values for points of " + std::to_string(dims_));
  const std::size_t count = clamped_k(k, rows_);
  const double* q = query.data();
  out.clear();
  out.reserve(count);
  // `out` is a max-heap on the search order while searching: its front is the k-th nearest so far.
  const auto offer = [&](const Neighbour& c) {
    if (out.size() < count) {
      out.push_back(c);
      std::push_heap(out.begin(), out.end());
    } else if (c < out.front()) {
      std::pop_heap(out.begin(), out.end());
      out.back() = c;
      std::push_heap(out.begin(), out.end());
    }
  };
  const auto scan_leaf = [&](const Node& n) {
    for (Eigen::Index s = n.begin; s < n.end; ++s) {
      const double bound = out.size() < count ? std::numeric_limits<double>::infinity() : out.front().d2;
      const double* p = point(s);
      // The same sum as squared_distance, stopped once past the k-th distance: a sum of squares only grows,
      // so the row would lose anyway.
      double d2 = 0.0;
      Eigen::Index j = 0;
      for (; j < dims_ && d2 <= bound; ++j) {
        const double d = p[j] - q[j];
        d2 += d * d;
      }
      if (j == dims_) offer({d2, order_[static_cast<std::size_t>(s)]});
    }
  };
  // Depth-first, nearer ball first; a ball is skipped when even its nearest possible row is too far.
  const auto far_enough = [&](int node, double centre_distance) {
    if (out.size() < count) return false;
    const double r = nodes_[static_cast<std::size_t>(node)].radius;
    return centre_distance - r - kPruneMargin * (centre_distance + r) > std::sqrt(out.front().d2);
  };
  const auto visit = [&](const auto& self, int node) -> void {
    const Node& n = nodes_[static_cast<std::size_t>(node)];
    if (n.left < 0) {
      scan_leaf(n);
      return;
    }
    const double dl = std::sqrt(squared_distance(q, centre(n.left), dims_));
    const double dr = std::sqrt(squared_distance(q, centre(n.right), dims_));
    const int first = dl <= dr ? n.left : n.right, second = dl <= dr ? n.right : n.left;
    const double d_first = std::min(dl, dr), d_second = dl <= dr ? dr : dl;
    if (!far_enough(first, d_first)) self(self, first);
    if (!far_enough(second, d_second)) self(self, second);
  };
  visit(visit, 0);
  std::sort_heap(out.begin(), out.end());
}

}  // namespace rehab
