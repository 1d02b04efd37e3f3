// The paper's band-pass filter on the rate of change of each joint angle: a sample whose rate lies outside
// the band learned from calibration data is a disturbance and is never used as a feature.
//
//   auto bounds = rehab::learn_rate_bounds(rates_of_all_calibration_samples, params);
//   rehab::RateGate gate(bounds, params.max_hold_s);
//   bool ok = gate.accept(t, angle);    // streaming, one sample at a time
#pragma once

#include <vector>

#include "rehab/core/params.hpp"

namespace rehab {

struct RateBounds {
  double lower_deg_s = 0.0;
  double upper_deg_s = 0.0;
  bool contains(double rate) const { return rate >= lower_deg_s && rate <= upper_deg_s; }
};

// Backward-difference rates of one uniformly sampled channel; NaN where either sample is NaN.
std::vector<double> backward_rates(const std::vector<double>& values, double rate_hz);

// Bounds from a pool of rates (NaNs ignored). Throws InputError when fewer than 20 finite rates exist.
RateBounds learn_rate_bounds(const std::vector<double>& rates, const RateFilterParams& params);

// Streaming gate for one channel. The rate is taken against the last accepted sample, so a spike costs
// one sample, not two; after max_hold_s of rejections the gate re-anchors on the current sample.
class RateGate final {
 public:
  RateGate(RateBounds bounds, double max_hold_s) : bounds_(bounds), max_hold_s_(max_hold_s) {}
  // False for NaN and for disturbances.
  bool accept(double t, double value);
  void reset() { has_anchor_ = false; }

 private:
  RateBounds bounds_;
  double max_hold_s_;
  bool has_anchor_ = false;
  double anchor_t_ = 0.0;
  double anchor_value_ = 0.0;
};

}  // namespace rehab
