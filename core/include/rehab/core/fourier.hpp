// Truncated Fourier series over one normalised cycle, s in [0, 1):
//   f(s) = a0 + sum_{n=1..N} (a_n cos(2 pi n s) + b_n sin(2 pi n s))
// coefficients stored as [a0, a1, b1, a2, b2, ...]. Linear in its coefficients, so a weighted sum of
// curves is the curve of the weighted sum of coefficients.
//
//   auto f = rehab::FourierSeries::fit(samples_at_j_over_n, 6);
//   double mid = f.evaluate(0.5);
#pragma once

#include <Eigen/Core>

namespace rehab {

class FourierSeries final {
 public:
  FourierSeries() = default;
  explicit FourierSeries(Eigen::VectorXd coefficients);  // size 2N+1, N >= 0

  // Least-squares fit to samples at s_j = j / size. Throws InputError unless size >= 2 order + 1.
  static FourierSeries fit(const Eigen::VectorXd& samples, int order);

  int order() const { return static_cast<int>((coefficients_.size() - 1) / 2); }
  const Eigen::VectorXd& coefficients() const { return coefficients_; }
  double evaluate(double s) const;  // periodic: s outside [0, 1) wraps
  // Phase in [0,1) of the maximum, found on a fine grid then refined; deterministic.
  double argmax() const;

 private:
  Eigen::VectorXd coefficients_ = Eigen::VectorXd::Zero(1);
};

}  // namespace rehab
