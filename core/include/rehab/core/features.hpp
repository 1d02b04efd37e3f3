// Per-cycle feature vectors in the paper's order, and time-normalised cycle curves.
//
//   x = (shoulder trough, shoulder peak, elbow trough, elbow peak)      -- the arm, drives
//   y = (hip trough, hip peak, knee peak, knee trough)                  -- the leg, is driven
//
// A trough/peak is the min/max of a centred moving average over the cycle's usable samples, which makes it
// robust to small wiggles; the phase (0..1 of the cycle) at which it occurs is kept for later modes.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "rehab/core/params.hpp"

namespace rehab {

using Vector4 = Eigen::Vector4d;

struct Extremes {
  Vector4 value = Vector4::Constant(0.0);
  Vector4 phase = Vector4::Constant(0.0);  // where each extreme lies, fraction of the cycle
};

// One channel's samples over a cycle, with a usable mask (false = NaN or rate-rejected).
struct ChannelWindow {
  const double* values = nullptr;
  const unsigned char* usable = nullptr;
  std::size_t size = 0;
};

// min and max (value, phase) of one channel's smoothed usable samples. Requires >= 1 usable sample.
struct MinMax {
  double min_value, min_phase, max_value, max_phase;
};
MinMax smoothed_min_max(const ChannelWindow& window, int smoothing_samples);

// Feature order helpers: the arm gives (min,max,min,max); the leg gives (hip min, hip max, knee max, knee
// min).
Extremes arm_features(const MinMax& shoulder, const MinMax& elbow);
Extremes leg_features(const MinMax& hip, const MinMax& knee);

// The cycle's curve resampled at `count` points s_j = j / count, j = 0..count-1, by linear interpolation
// of the samples (spaced uniformly over the cycle). Returns false when a point would touch a NaN.
bool time_normalise(const double* values, std::size_t size, int count, Eigen::VectorXd& out);

}  // namespace rehab
