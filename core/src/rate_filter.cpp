#include "rehab/core/rate_filter.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab {

std::vector<double> backward_rates(const std::vector<double>& values, double rate_hz) {
  std::vector<double> rates(values.size(), std::nan(""));
  for (std::size_t i = 1; i < values.size(); ++i) rates[i] = (values[i] - values[i - 1]) * rate_hz;
  return rates;  // NaN propagates through the subtraction
}

namespace {

// Linear-interpolated percentile, p in [0, 100], of `values` (reordered): the two order statistics it needs
// by selection, O(n), instead of sorting every rate sample of a calibration.
double percentile(std::vector<double>& values, double p) {
  const double pos = p / 100.0 * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(lo), values.end());
  const double at_lo = values[lo];
  if (lo + 1 >= values.size()) return at_lo;
  const double at_hi = *std::min_element(values.begin() + static_cast<std::ptrdiff_t>(lo) + 1, values.end());
  return at_lo + (pos - static_cast<double>(lo)) * (at_hi - at_lo);
}

}  // namespace

RateBounds learn_rate_bounds(const std::vector<double>& rates, const RateFilterParams& params) {
  std::vector<double> finite;
  finite.reserve(rates.size());
  for (double r : rates)
    if (std::isfinite(r)) finite.push_back(r);
  require(finite.size() >= 20, "rate filter: need at least 20 finite rate samples to learn bounds, got " +
                                   std::to_string(finite.size()));
  const double lo = percentile(finite, params.lower_percentile);
  const double hi = percentile(finite, params.upper_percentile);
  const double margin = params.margin_fraction * (hi - lo);
  return RateBounds{std::min(lo - margin, -params.min_half_width_deg_s),
                    std::max(hi + margin, params.min_half_width_deg_s)};
}

bool RateGate::accept(double t, double value) {
  if (!std::isfinite(value)) return false;
  if (!has_anchor_) {
    has_anchor_ = true;
    anchor_t_ = t;
    anchor_value_ = value;
    return true;
  }
  const double dt = t - anchor_t_;
  const bool in_band = dt > 0.0 && bounds_.contains((value - anchor_value_) / dt);
  if (in_band || dt > max_hold_s_) {
    anchor_t_ = t;
    anchor_value_ = value;
  }
  return in_band;
}

}  // namespace rehab
