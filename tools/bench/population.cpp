#include "population.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "rehab/core/resample.hpp"

namespace rehab::bench {

std::vector<Trial> perturbed_population(const std::vector<Trial>& sources, std::size_t trials,
                                        std::uint32_t seed) {
  if (sources.empty()) throw std::invalid_argument("perturbed_population: no source trials");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> stretch(0.85, 1.15);
  std::uniform_real_distribution<double> scale(0.9, 1.1);
  std::uniform_real_distribution<double> offset(-3.0, 3.0);
  std::vector<Trial> out;
  out.reserve(trials);
  for (std::size_t k = 0; k < trials; ++k) {
    Trial t = sources[k % sources.size()];
    const double rate = t.rate_hz;
    // Stretch: the same samples at a slower or faster clock, then back onto the original rate's grid.
    const double f = stretch(rng);
    t.rate_hz = rate / f;
    for (double& s : t.time_s) s *= f;
    for (double& s : t.foot_strikes_s) s *= f;
    for (double& s : t.foot_offs_s) s *= f;
    t = resample(t, rate);
    for (auto& channel : t.angles_deg) {
      double sum = 0.0;
      std::size_t n = 0;
      for (double v : channel)
        if (std::isfinite(v)) sum += v, ++n;
      const double mean = n > 0 ? sum / static_cast<double>(n) : 0.0;
      const double a = scale(rng), b = offset(rng);
      for (double& v : channel) v = mean + a * (v - mean) + b;  // NaN (a gap) stays NaN
    }
    t.name = t.name + "#" + std::to_string(k);
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace rehab::bench
