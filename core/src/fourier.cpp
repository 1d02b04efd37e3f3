#include "rehab/core/fourier.hpp"

#include <Eigen/QR>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "rehab/core/error.hpp"

namespace rehab {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;

// The least-squares projection onto the basis of `order` at n uniform samples (coefficients = P samples),
// made once per (n, order) and thread: calibration fits tens of thousands of curves of one length, and
// rebuilding the basis (its cosines and sines) and its QR for each was a tenth of a large calibration. A few
// lengths at most are in use; the cache is dropped if callers ever use many.
const Eigen::MatrixXd& projection(Eigen::Index n, int order) {
  thread_local std::map<std::pair<Eigen::Index, int>, Eigen::MatrixXd> cache;
  const auto key = std::make_pair(n, order);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  if (cache.size() >= 16) cache.clear();
  Eigen::MatrixXd basis(n, 2 * order + 1);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double s = static_cast<double>(j) / static_cast<double>(n);
    basis(j, 0) = 1.0;
    for (int k = 1; k <= order; ++k) {
      basis(j, 2 * k - 1) = std::cos(kTwoPi * k * s);
      basis(j, 2 * k) = std::sin(kTwoPi * k * s);
    }
  }
  const Eigen::MatrixXd p = basis.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(n, n));
  return cache.emplace(key, p).first->second;
}
}  // namespace

FourierSeries::FourierSeries(Eigen::VectorXd coefficients) : coefficients_(std::move(coefficients)) {
  require(coefficients_.size() >= 1 && coefficients_.size() % 2 == 1,
          "Fourier series needs 2N+1 coefficients, got " + std::to_string(coefficients_.size()));
}

FourierSeries FourierSeries::fit(const Eigen::VectorXd& samples, int order) {
  const auto n = samples.size();
  require(order >= 0 && n >= 2 * order + 1, "Fourier fit of order " + std::to_string(order) +
                                                " needs at least " + std::to_string(2 * order + 1) +
                                                " samples, got " + std::to_string(n));
  require(samples.allFinite(), "Fourier fit: samples must be finite");
  return FourierSeries(projection(n, order) * samples);
}

double FourierSeries::evaluate(double s) const {
  double v = coefficients_[0];
  for (int k = 1; k <= order(); ++k) {
    v +=
        coefficients_[2 * k - 1] * std::cos(kTwoPi * k * s) + coefficients_[2 * k] * std::sin(kTwoPi * k * s);
  }
  return v;
}

double FourierSeries::argmax() const {
  constexpr int kGrid = 1000;
  int best = 0;
  double best_value = evaluate(0.0);
  for (int i = 1; i < kGrid; ++i) {
    const double v = evaluate(static_cast<double>(i) / kGrid);
    if (v > best_value) {
      best_value = v;
      best = i;
    }
  }
  // Golden-section refinement inside the neighbouring grid cells.
  double lo = (best - 1.0) / kGrid, hi = (best + 1.0) / kGrid;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 40; ++it) {
    const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
    if (evaluate(a) > evaluate(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  double s = 0.5 * (lo + hi);
  s -= std::floor(s);
  return s;
}

}  // namespace rehab
