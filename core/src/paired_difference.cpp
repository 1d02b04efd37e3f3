#include "rehab/core/paired_difference.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "rehab/core/error.hpp"

namespace rehab {

const char* to_string(PairedVerdict v) {
  switch (v) {
    case PairedVerdict::kNoData:
      return "no data";
    case PairedVerdict::kLower:
      return "lower";
    case PairedVerdict::kHigher:
      return "higher";
    case PairedVerdict::kUnresolved:
      return "unresolved";
  }
  return "?";
}

namespace {

// An index in [0, n) from the generator's raw 64-bit output (mt19937_64's sequence is fixed by the standard;
// std::uniform_int_distribution differs between standard libraries, and the interval must not). The modulo
// bias is below n / 2^64.
std::size_t draw(std::mt19937_64& rng, std::size_t n) { return static_cast<std::size_t>(rng() % n); }

// The q-quantile of sorted values, linear between order statistics.
double quantile(const std::vector<double>& sorted, double q) {
  const double at = q * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(at));
  const std::size_t j = std::min(i + 1, sorted.size() - 1);
  return sorted[i] + (at - static_cast<double>(i)) * (sorted[j] - sorted[i]);
}

}  // namespace

PairedDifference paired_difference(const std::vector<Pair>& pairs, const BootstrapOptions& options) {
  require(options.resamples >= 100,
          "paired_difference: resamples must be >= 100, got " + std::to_string(options.resamples));
  require(options.confidence > 0.0 && options.confidence < 1.0,
          "paired_difference: confidence must be in (0, 1), got " + std::to_string(options.confidence));
  PairedDifference out;
  out.mean = out.low = out.high = std::nan("");
  // Per group: the sum of its differences and how many; a resampled group brings both.
  std::map<std::size_t, std::pair<double, std::size_t>> by_group;
  std::vector<double> diffs;
  for (const Pair& p : pairs) {
    if (!std::isfinite(p.value) || !std::isfinite(p.reference)) continue;
    const double d = p.value - p.reference;
    diffs.push_back(d);
    auto& g = by_group[p.group];
    g.first += d;
    ++g.second;
  }
  out.pairs = diffs.size();
  out.groups = by_group.size();
  if (diffs.empty()) return out;
  double sum = 0.0;
  for (double d : diffs) sum += d;
  out.mean = sum / static_cast<double>(diffs.size());
  out.verdict = PairedVerdict::kUnresolved;
  if (diffs.size() < 2) return out;

  out.by_group = by_group.size() >= options.min_groups;
  std::vector<std::pair<double, std::size_t>> groups;
  for (const auto& [id, g] : by_group) groups.push_back(g);
  std::mt19937_64 rng(options.seed);
  std::vector<double> means;
  means.reserve(static_cast<std::size_t>(options.resamples));
  for (int r = 0; r < options.resamples; ++r) {
    double s = 0.0;
    std::size_t n = 0;
    if (out.by_group) {
      for (std::size_t k = 0; k < groups.size(); ++k) {
        const auto& g = groups[draw(rng, groups.size())];
        s += g.first;
        n += g.second;
      }
    } else {
      for (std::size_t k = 0; k < diffs.size(); ++k) s += diffs[draw(rng, diffs.size())];
      n = diffs.size();
    }
    means.push_back(s / static_cast<double>(n));
  }
  std::sort(means.begin(), means.end());
  const double tail = (1.0 - options.confidence) / 2.0;
  out.low = quantile(means, tail);
  out.high = quantile(means, 1.0 - tail);
  if (out.high < 0.0)
    out.verdict = PairedVerdict::kLower;
  else if (out.low > 0.0)
    out.verdict = PairedVerdict::kHigher;
  return out;
}

}  // namespace rehab
