// A calibration population of any size from the bundled real walks (docs/BENCHMARKS.md "Calibration at
// population scale"): each synthetic trial is a real trial, time-stretched by a factor in [0.85, 1.15]
// (resampled back to its rate) and, per channel, scaled about its mean by [0.9, 1.1] and offset by
// [-3, 3] deg. So cycle counts, rates and the rejections of real data carry over, and no two trials are
// equal (k-means and the cross-validation see a spread, not copies). Pure and seeded: the same call gives
// the same trials.
//
//   std::vector<rehab::Trial> pop = rehab::bench::perturbed_population(bandai_trials, 2000, /*seed=*/1);
#pragma once

#include <cstdint>
#include <vector>

#include "rehab/core/trial.hpp"

namespace rehab::bench {

std::vector<Trial> perturbed_population(const std::vector<Trial>& sources, std::size_t trials,
                                        std::uint32_t seed);

}  // namespace rehab::bench
