#include "rehab/core/fourier.hpp"

#include <gtest/gtest.h>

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

TEST(Fourier, TooFewSamplesIsAnError) {
  EXPECT_THROW(FourierSeries::fit(Eigen::VectorXd::Zero(5), 3), InputError);
  EXPECT_THROW(FourierSeries(Eigen::VectorXd::Zero(4)), InputError);
}

}  // namespace
}  // namespace rehab
