#include "rehab/core/features.hpp"

#include <cmath>
#include <limits>

namespace rehab {

MinMax smoothed_min_max(const ChannelWindow& w, int smoothing_samples) {
  const int half = smoothing_samples / 2;
  const auto n = static_cast<long>(w.size);
  MinMax r{std::numeric_limits<double>::infinity(), 0.0, -std::numeric_limits<double>::infinity(), 0.0};
  const double to_phase = w.size > 0 ? 1.0 / static_cast<double>(w.size) : 0.0;
  for (long i = 0; i < n; ++i) {
    if (!w.usable[i]) continue;
    double sum = 0.0;
    int count = 0;
    for (long j = std::max(0L, i - half); j <= std::min(n - 1, i + half); ++j) {
      if (!w.usable[j]) continue;
      sum += w.values[j];
      ++count;
    }
    const double v = sum / count;
    const double phase = static_cast<double>(i) * to_phase;
    if (v < r.min_value) {
      r.min_value = v;
      r.min_phase = phase;
    }
    if (v > r.max_value) {
      r.max_value = v;
      r.max_phase = phase;
    }
  }
  return r;
}

Extremes arm_features(const MinMax& shoulder, const MinMax& elbow) {
  Extremes e;
  e.value << shoulder.min_value, shoulder.max_value, elbow.min_value, elbow.max_value;
  e.phase << shoulder.min_phase, shoulder.max_phase, elbow.min_phase, elbow.max_phase;
  return e;
}

Extremes leg_features(const MinMax& hip, const MinMax& knee) {
  Extremes e;
  e.value << hip.min_value, hip.max_value, knee.max_value, knee.min_value;
  e.phase << hip.min_phase, hip.max_phase, knee.max_phase, knee.min_phase;
  return e;
}

bool time_normalise(const double* values, std::size_t size, int count, Eigen::VectorXd& out) {
  out.resize(count);
  if (size < 2) return false;
  for (int j = 0; j < count; ++j) {
    const double pos = static_cast<double>(j) / count * static_cast<double>(size);
    auto i0 = static_cast<std::size_t>(pos);
    if (i0 >= size - 1) i0 = size - 2;
    const double frac = std::min(1.0, pos - static_cast<double>(i0));
    const double v = values[i0] + frac * (values[i0 + 1] - values[i0]);
    if (!std::isfinite(v)) return false;
    out[j] = v;
  }
  return true;
}

}  // namespace rehab
