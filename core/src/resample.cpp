#include "rehab/core/resample.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab {

namespace {

// Rates this close are the same rate: a copy keeps the samples bit-identical.
bool same_rate(double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(a, b); }

// Catmull-Rom segment between p1 (s = 0) and p2 (s = 1), tangents from the neighbours p0 and p3.
double catmull_rom(double p0, double p1, double p2, double p3, double s) {
  const double s2 = s * s;
  const double s3 = s2 * s;
  return 0.5 * (2.0 * p1 + (p2 - p0) * s + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * s2 +
                (3.0 * (p1 - p2) + p3 - p0) * s3);
}

// Value at fractional input index u in [0, n-1]. At the ends the missing neighbour is the end sample
// itself (a one-sided tangent), so the curve never reaches outside the recorded samples.
double interpolate(const std::vector<double>& x, double u) {
  const std::size_t last = x.size() - 1;
  const std::size_t i = std::min(static_cast<std::size_t>(u), last - 1);
  const double s = u - static_cast<double>(i);
  // A new sample that lands on an old one is that sample: its stencil is the sample alone, so a
  // neighbouring gap does not blank a value that was actually measured.
  constexpr double kOnSample = 1e-9;
  if (s < kOnSample) return x[i];
  if (s > 1.0 - kOnSample) return x[i + 1];
  const double p0 = x[i == 0 ? 0 : i - 1];
  const double p3 = x[std::min(i + 2, last)];
  // Arithmetic carries a NaN from any of the four stencil points into the result: gaps stay gaps.
  return catmull_rom(p0, x[i], x[i + 1], p3, s);
}

// The most samples a resampled trial may have: 10^8 is 11 days at 100 Hz. A file's rate is its own word, and
// a damaged one (a C3D frame rate of 1e-38 Hz) must be an error here, not a size no memory can hold.
constexpr double kMaxOutputSamples = 1e8;

// Number of new samples on [0, last time]: the grid never runs past the last recorded sample.
std::size_t output_size(const Trial& trial, double output_rate) {
  const double duration = static_cast<double>(trial.size() - 1) / trial.rate_hz;
  // The small slack keeps a grid point that falls on the last sample up to rounding (3 s * 100 Hz).
  const double n = std::floor(duration * output_rate * (1.0 + 1e-12) + 1e-9) + 1.0;
  require(n <= kMaxOutputSamples,
          message_prefix(trial) + "resampling " + std::to_string(trial.size()) + " samples at " +
              std::to_string(trial.rate_hz) + " Hz to " + std::to_string(output_rate) +
              " Hz would give more than 10^8 samples: is the file's sample rate right?");
  return static_cast<std::size_t>(n);
}

}  // namespace

Trial resample(const Trial& trial, double rate_hz) {
  require(
      std::isfinite(rate_hz) && rate_hz > 0.0,
      message_prefix(trial) + "resample rate_hz must be a finite number > 0, got " + std::to_string(rate_hz));
  validate(trial);
  if (same_rate(trial.rate_hz, rate_hz)) return trial;

  Trial out = trial;  // name, side, format, start time and events carry over unchanged
  out.rate_hz = rate_hz;
  const std::size_t n = output_size(trial, rate_hz);
  out.time_s.resize(n);
  for (std::size_t j = 0; j < n; ++j) out.time_s[j] = static_cast<double>(j) / rate_hz;

  const double last_index = static_cast<double>(trial.size() - 1);
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    std::vector<double>& values = out.angles_deg[c];
    values.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      // Position in input samples, computed from the index (not accumulated) so it does not drift.
      const double u = std::min(static_cast<double>(j) * trial.rate_hz / rate_hz, last_index);
      values[j] = interpolate(trial.angles_deg[c], u);
    }
  }
  return out;
}

}  // namespace rehab
