#include "rehab/core/fourier.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

constexpr double kTwoPi = 6.283185307179586;

TEST(Fourier, FitReproducesAKnownSeries) {
  Eigen::VectorXd truth(7);
  truth << 12.0, 3.0, -20.0, 1.5, 4.0, -0.5, 0.25;
  const FourierSeries f(truth);
  Eigen::VectorXd samples(100);
  for (int j = 0; j < 100; ++j) samples[j] = f.evaluate(j / 100.0);
  const FourierSeries g = FourierSeries::fit(samples, 3);
  EXPECT_LT((g.coefficients() - truth).cwiseAbs().maxCoeff(), 1e-10);
  // A higher order fit finds zero for the harmonics that are not there.
  const FourierSeries h = FourierSeries::fit(samples, 6);
  EXPECT_LT(h.coefficients().tail(6).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Fourier, EvaluateWrapsAndArgmaxFindsThePeak) {
  Eigen::VectorXd c(3);
  c << 0.0, std::cos(kTwoPi * 0.3), std::sin(kTwoPi * 0.3);  // cos(2 pi (s - 0.3)): peak at 0.3
  const FourierSeries f(c);
  EXPECT_NEAR(f.evaluate(1.3), f.evaluate(0.3), 1e-12);
  EXPECT_NEAR(f.argmax(), 0.3, 1e-6);
}

// evaluate rotates one cos/sin pair up the harmonics. The definition it must meet, a cos and a sin per
// harmonic, is written out here in long double; the rotation's rounding, about one unit in the last place
// per harmonic, stays within 2e-14 of the coefficients' sum (the per-harmonic cos/sin in double: 1e-14) at
// every order the parameters allow (up to 20) and over more than one period.
TEST(Fourier, EvaluateMatchesACosAndSinPerHarmonic) {
  const long double two_pi = 6.283185307179586476925286766559L;
  for (int order : {0, 1, 4, 6, 12, 20}) {
    Eigen::VectorXd c(2 * order + 1);
    for (Eigen::Index i = 0; i < c.size(); ++i) c[i] = 40.0 * std::sin(1.7 * static_cast<double>(i) + 0.3);
    const FourierSeries f(c);
    double worst = 0.0;
    for (int j = -2000; j <= 4000; ++j) {
      const double s = j / 2000.0 + 1e-4;  // -1 .. 2: wraps both ways
      long double direct = c[0];
      for (int k = 1; k <= order; ++k) {
        const long double angle = two_pi * k * static_cast<long double>(s);
        direct += c[2 * k - 1] * std::cos(angle) + c[2 * k] * std::sin(angle);
      }
      worst = std::max(worst, static_cast<double>(std::abs(f.evaluate(s) - direct)));
    }
    EXPECT_LE(worst, 2e-14 * c.cwiseAbs().sum()) << "order " << order;
  }
}

TEST(Fourier, TooFewSamplesIsAnError) {
  EXPECT_THROW(FourierSeries::fit(Eigen::VectorXd::Zero(5), 3), InputError);
  EXPECT_THROW(FourierSeries(Eigen::VectorXd::Zero(4)), InputError);
}

}  // namespace
}  // namespace rehab
