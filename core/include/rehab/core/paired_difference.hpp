// A mode against a reference (the baseline) cycle by cycle: the mean paired difference with a 95 %
// percentile-bootstrap interval, and whether that interval says the mode is lower, higher or cannot tell.
//
//   std::vector<rehab::Pair> pairs = {{mode_rmse, baseline_rmse, trial_index}, ...};  // one per cycle
//   rehab::PairedDifference d = rehab::paired_difference(pairs);
//   if (d.verdict == rehab::PairedVerdict::kLower) ...   // the mode's error is lower, interval below zero
//
// Cycles of one trial are not independent (same walker, same day), so with several trials the bootstrap
// resamples whole trials (a cluster bootstrap); with fewer it resamples cycles and says so (by_group). The
// generator is seeded, so the same pairs always give the same interval (a report is reproducible).
// Self-contained: needs only the standard library and rehab/core/error.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rehab {

struct Pair {
  double value = 0.0;      // e.g. the mode's played RMSE over one cycle
  double reference = 0.0;  // the baseline's over the same cycle
  std::size_t group = 0;   // the trial the cycle belongs to
};

enum class PairedVerdict {
  kNoData,      // no finite pair
  kLower,       // the whole interval is below zero: value < reference
  kHigher,      // the whole interval is above zero: value > reference
  kUnresolved,  // the interval spans zero (or there are too few pairs for one): too few cycles to rank
};
const char* to_string(PairedVerdict v);

struct BootstrapOptions {
  int resamples = 4000;
  std::uint64_t seed = 20260611;  // fixed: the page says the same thing every time it is made
  double confidence = 0.95;
  std::size_t min_groups = 5;  // resample whole groups from this many on; single pairs below
};

struct PairedDifference {
  std::size_t pairs = 0;   // finite pairs used
  std::size_t groups = 0;  // distinct groups among them
  bool by_group = false;   // the bootstrap resampled whole groups (else single pairs)
  double mean = 0.0;       // mean of value - reference over the pairs; NaN without pairs
  double low = 0.0;        // interval ends; NaN with fewer than 2 pairs
  double high = 0.0;
  PairedVerdict verdict = PairedVerdict::kNoData;
};

// Pairs with a non-finite value or reference are left out. Throws InputError for resamples < 100 or a
// confidence outside (0, 1).
PairedDifference paired_difference(const std::vector<Pair>& pairs, const BootstrapOptions& options = {});

}  // namespace rehab
