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

// A cos and a sin per harmonic: what argmax compares. Its grid and golden-section steps pick between values
// that differ in the last places near a flat peak, so a change of arithmetic there moves the peak the
// evaluator times (by up to a grid cell where two peaks are nearly equal); evaluate() is free to be faster.
double evaluate_per_harmonic(const Eigen::VectorXd& c, double s) {
  double v = c[0];
  for (Eigen::Index k = 1; 2 * k < c.size(); ++k)
    v += c[2 * k - 1] * std::cos(kTwoPi * static_cast<double>(k) * s) +
         c[2 * k] * std::sin(kTwoPi * static_cast<double>(k) * s);
  return v;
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
  // One cos/sin pair, the higher harmonics by rotating it (angle addition): the mapper evaluates two series
  // per sample, and a cos and a sin per harmonic were most of a push. The rotation's rounding grows by about
  // one unit in the last place per harmonic, so to 1e-14 of the coefficients at the orders in use.
  double v = coefficients_[0];
  const int n = order();
  if (n == 0) return v;
  const double c1 = std::cos(kTwoPi * s), s1 = std::sin(kTwoPi * s);
  double ck = c1, sk = s1;
  for (int k = 1; k <= n; ++k) {
    v += coefficients_[2 * k - 1] * ck + coefficients_[2 * k] * sk;
    const double next_c = ck * c1 - sk * s1;
    sk = sk * c1 + ck * s1;
    ck = next_c;
  }
  return v;
}

double FourierSeries::argmax() const {
  constexpr int kGrid = 1000;
  int best = 0;
  double best_value = evaluate_per_harmonic(coefficients_, 0.0);
  for (int i = 1; i < kGrid; ++i) {
    const double v = evaluate_per_harmonic(coefficients_, static_cast<double>(i) / kGrid);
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
    if (evaluate_per_harmonic(coefficients_, a) > evaluate_per_harmonic(coefficients_, b)) {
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
