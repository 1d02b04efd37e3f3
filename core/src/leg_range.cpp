#include "rehab/core/leg_range.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rehab/core/error.hpp"

namespace rehab {

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr int kGrid = 1024;  // phases j / kGrid; the slope bound covers what lies between them

// Rows: grid phases; columns: the Fourier basis [1, cos 2 pi s, sin 2 pi s, cos 4 pi s, ...].
Eigen::MatrixXd basis(Eigen::Index coefficients) {
  Eigen::MatrixXd b(kGrid, coefficients);
  for (int j = 0; j < kGrid; ++j) {
    const double s = static_cast<double>(j) / kGrid;
    b(j, 0) = 1.0;
    for (Eigen::Index c = 1; c < coefficients; ++c) {
      const double n = static_cast<double>((c + 1) / 2);
      b(j, c) = c % 2 == 1 ? std::cos(kTwoPi * n * s) : std::sin(kTwoPi * n * s);
    }
  }
  return b;
}

// Max and min over the box [lo, hi] of w . x, exactly: each term at the corner that makes it largest.
double box_max(const Eigen::VectorXd& w, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  return w.cwiseProduct(lo).cwiseMax(w.cwiseProduct(hi)).sum();
}
double box_min(const Eigen::VectorXd& w, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  return w.cwiseProduct(lo).cwiseMin(w.cwiseProduct(hi)).sum();
}

JointRange hull(const JointRange& a, const JointRange& b) {
  return {std::min(a.min_deg, b.min_deg), std::max(a.max_deg, b.max_deg)};
}

// The range over phase and over the box [lo, hi] of the series with coefficients offset + gain x.
JointRange affine_range(const Eigen::VectorXd& offset, const Eigen::MatrixXd& gain, const Eigen::VectorXd& lo,
                        const Eigen::VectorXd& hi) {
  const Eigen::MatrixXd b = basis(offset.size());
  const Eigen::VectorXd base = b * offset;
  const Eigen::MatrixXd w = b * gain;  // grid x inputs
  JointRange r{INFINITY, -INFINITY};
  for (Eigen::Index j = 0; j < kGrid; ++j) {
    const Eigen::VectorXd wj = w.row(j).transpose();
    r.max_deg = std::max(r.max_deg, base[j] + box_max(wj, lo, hi));
    r.min_deg = std::min(r.min_deg, base[j] - box_max(-wj, lo, hi));
  }
  // Slope over phase: |d/ds| <= sum over harmonics of 2 pi n |coefficient|, each coefficient at its largest
  // magnitude over the box.
  double slope = 0.0;
  for (Eigen::Index c = 1; c < offset.size(); ++c) {
    const Eigen::VectorXd g = gain.row(c).transpose();
    const double largest = std::max(std::abs(offset[c] + box_max(g, lo, hi)), std::abs(offset[c] + box_min(g, lo, hi)));
    slope += kTwoPi * static_cast<double>((c + 1) / 2) * largest;
  }
  const double margin = slope * 0.5 / kGrid;
  return {r.min_deg - margin, r.max_deg + margin};
}

JointRange curve_range(const Eigen::VectorXd& coefficients) {
  const Eigen::VectorXd none(0);
  return affine_range(coefficients, Eigen::MatrixXd(coefficients.size(), 0), none, none);
}

// Every row of `rows` (one curve's coefficients each): a convex combination of them stays in their hull.
JointRange rows_range(const Eigen::MatrixXd& rows) {
  JointRange r{INFINITY, -INFINITY};
  for (Eigen::Index i = 0; i < rows.rows(); ++i) r = hull(r, curve_range(rows.row(i).transpose()));
  return r;
}

struct Ranges {
  JointRange hip, knee;
};

Ranges mean_curve(const Model& m) {
  return {curve_range(m.mean_curve.hip.coefficients()), curve_range(m.mean_curve.knee.coefficients())};
}

Ranges hull(const Ranges& a, const Ranges& b) { return {hull(a.hip, b.hip), hull(a.knee, b.knee)}; }

Ranges neighbours(const WholeCycleMap& w) {
  const Eigen::Index half = w.calibration_targets.cols() / 2;
  return {rows_range(w.calibration_targets.leftCols(half)), rows_range(w.calibration_targets.rightCols(half))};
}

// The out-of-calibration curve of the modes that check for an unusual arm (restore()).
Ranges fallback(const Model& m) {
  return m.params.whole_cycle.neighbour_fallback == 1 && m.whole_cycle.has_neighbours() ? neighbours(m.whole_cycle)
                                                                                        : mean_curve(m);
}

Ranges whole_cycle(const Model& m) {
  const WholeCycleMap& w = m.whole_cycle;
  // coefficients = output_mean + W^T ((u - mean) / scale), u clamped to [input_min, input_max].
  const Eigen::MatrixXd gain = w.weights.transpose() * w.input_scale.cwiseInverse().asDiagonal();
  const Eigen::VectorXd offset = w.output_mean - gain * w.input_mean;
  const Eigen::Index half = offset.size() / 2;
  Ranges ridge{affine_range(offset.head(half), gain.topRows(half), w.input_min, w.input_max),
               affine_range(offset.tail(half), gain.bottomRows(half), w.input_min, w.input_max)};
  if (w.neighbour_weight <= 0.0 || !w.has_neighbours()) return ridge;
  const Ranges near = neighbours(w);
  const double a = 1.0 - w.neighbour_weight, b = w.neighbour_weight;
  auto mix = [&](const JointRange& x, const JointRange& y) {
    return JointRange{a * x.min_deg + b * y.min_deg, a * x.max_deg + b * y.max_deg};
  };
  return {mix(ridge.hip, near.hip), mix(ridge.knee, near.knee)};
}

Eigen::Vector4d column_min(const Eigen::MatrixXd& m, Eigen::Index first) {
  return m.middleCols(first, 4).colwise().minCoeff().transpose();
}
Eigen::Vector4d column_max(const Eigen::MatrixXd& m, Eigen::Index first) {
  return m.middleCols(first, 4).colwise().maxCoeff().transpose();
}

Ranges paper(const Model& m) {
  require(m.calibration_features.rows() > 0 && m.calibration_features.cols() == 8,
          "leg range: the model has no calibration features (the paper modes are bounded over their box)");
  // a = R^-1 (T x + b): the curve's coefficients sum_k a_k f_k are affine in x.
  const auto lu = m.reference_vectors.fullPivLu();
  const Eigen::Matrix4d M = lu.solve(m.map.T);
  const Eigen::Vector4d c = lu.solve(m.map.b);
  const Eigen::VectorXd lo = column_min(m.calibration_features, 0), hi = column_max(m.calibration_features, 0);
  auto joint = [&](bool hip) {
    const auto& first = hip ? m.reference_curves.front().hip : m.reference_curves.front().knee;
    Eigen::MatrixXd f(first.coefficients().size(), static_cast<Eigen::Index>(m.reference_curves.size()));
    for (std::size_t k = 0; k < m.reference_curves.size(); ++k)
      f.col(static_cast<Eigen::Index>(k)) =
          (hip ? m.reference_curves[k].hip : m.reference_curves[k].knee).coefficients();
    return affine_range(f * c, f * M, lo, hi);
  };
  return {joint(true), joint(false)};
}

Ranges shape(const Model& m) {
  // y' = T x + b, clamped to the calibration leg range; the mean curve mapped through (trough, peak) of each
  // joint: y = (hip trough, hip peak, knee peak, knee trough).
  require(m.calibration_features.rows() > 0 && m.calibration_features.cols() == 8,
          "leg range: the model has no calibration features (the shape mode is clamped to their range)");
  const Eigen::Vector4d lo = column_min(m.calibration_features, 4), hi = column_max(m.calibration_features, 4);
  return {JointRange{lo[0], std::max(hi[0], hi[1])}, JointRange{lo[3], std::max(hi[3], hi[2])}};
}

std::string deg(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

}  // namespace

LegRange leg_range(const Model& m, MapperMode mode) {
  const bool checks_unusual = mode != MapperMode::kPaper && mode != MapperMode::kBaseline && !m.whole_cycle.empty();
  Ranges r;
  switch (mode) {
    case MapperMode::kBaseline:
      r = mean_curve(m);
      break;
    case MapperMode::kPaper:
    case MapperMode::kPaperTimed:
      r = paper(m);
      break;
    case MapperMode::kShape:
      r = shape(m);
      break;
    case MapperMode::kWholeCycle:
    case MapperMode::kWholeCyclePhase:
      r = m.whole_cycle.empty() ? mean_curve(m) : whole_cycle(m);
      break;
  }
  if (checks_unusual) r = hull(r, fallback(m));
  return {r.hip, r.knee};
}

std::vector<std::string> leg_range_violations(const LegRange& range, const JointRange& hip_limits,
                                              const JointRange& knee_limits) {
  std::vector<std::string> out;
  auto check = [&](const char* joint, const JointRange& r, const JointRange& limit) {
    if (r.max_deg > limit.max_deg)
      out.push_back(std::string(joint) + " reaches " + deg(r.max_deg) + " deg, " + deg(r.max_deg - limit.max_deg) +
                    " deg above its maximum " + deg(limit.max_deg) + " deg");
    if (r.min_deg < limit.min_deg)
      out.push_back(std::string(joint) + " reaches " + deg(r.min_deg) + " deg, " + deg(limit.min_deg - r.min_deg) +
                    " deg below its minimum " + deg(limit.min_deg) + " deg");
  };
  check("hip", range.hip, hip_limits);
  check("knee", range.knee, knee_limits);
  return out;
}

}  // namespace rehab
