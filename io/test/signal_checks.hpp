// Small signal checks shared by the importer tests: value ranges and gait-cycle peaks of real angles.
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace rehab::test {

inline std::pair<double, double> range(const std::vector<double>& x) {
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  return {*lo, *hi};
}

// Frames that are the maximum of +-`half_window` frames and above `threshold`: one per gait cycle.
inline std::vector<std::size_t> peaks(const std::vector<double>& x, double threshold,
                                      std::size_t half_window) {
  std::vector<std::size_t> found;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > threshold)) continue;
    const std::size_t lo = i >= half_window ? i - half_window : 0;
    const std::size_t hi = std::min(x.size() - 1, i + half_window);
    if (*std::max_element(x.begin() + static_cast<long>(lo), x.begin() + static_cast<long>(hi) + 1) == x[i]) {
      found.push_back(i);
    }
  }
  return found;
}

}  // namespace rehab::test
