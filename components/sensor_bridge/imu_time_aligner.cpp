#include "imu_time_aligner.hpp"

#include <algorithm>
#include <limits>

#include "rehab/core/error.hpp"

namespace rehab::components {

ImuTimeAligner::ImuTimeAligner(std::size_t segments, const AlignerLimits& limits)
    : segments_(segments), limits_(limits) {
  require(segments >= 1 && segments <= imu::kImuSegmentCount, "imu time alignment: 1 to 6 segments");
  require(limits.tolerance_ns >= 0 && limits.max_lag_ns > 0 && limits.max_pending > 0,
          "imu time alignment: the tolerance must be >= 0, the lag and pending limits > 0");
}

void ImuTimeAligner::push(std::size_t segment, std::int64_t stamp_ns, const imu::ImuSample& sample,
                          std::vector<Set>& out) {
  if (segment >= segments_) return;
  if (last_[segment] && stamp_ns <= *last_[segment]) {
    ++counts_.out_of_order[segment];
    return;
  }
  last_[segment] = stamp_ns;
  ++counts_.samples[segment];
  pending_[segment].push_back({stamp_ns, sample});
  newest_ = newest_ ? std::max(*newest_, stamp_ns) : stamp_ns;
  drain(out);
}

void ImuTimeAligner::drop_at(std::int64_t t) {
  for (std::size_t s = 0; s < segments_; ++s)
    if (!pending_[s].empty() && pending_[s].front().stamp_ns - t <= limits_.tolerance_ns)
      pending_[s].pop_front();
}

void ImuTimeAligner::drain(std::vector<Set>& out) {
  for (;;) {
    std::int64_t t = std::numeric_limits<std::int64_t>::max();
    bool all = true;
    std::size_t most = 0;
    for (std::size_t s = 0; s < segments_; ++s) {
      if (pending_[s].empty()) {
        all = false;
        continue;
      }
      t = std::min(t, pending_[s].front().stamp_ns);
      most = std::max(most, pending_[s].size());
    }
    if (t == std::numeric_limits<std::int64_t>::max()) return;  // nothing pending
    if (all) {
      bool complete = true;
      for (std::size_t s = 0; s < segments_; ++s)
        complete = complete && pending_[s].front().stamp_ns - t <= limits_.tolerance_ns;
      if (complete) {
        Set set;
        set.stamp_ns = t;
        for (std::size_t s = 0; s < segments_; ++s) {
          set.samples[s] = pending_[s].front().sample;
          pending_[s].pop_front();
        }
        ++counts_.sets_complete;
        out.push_back(set);
      } else {
        // A segment's next sample is past this instant: it has none here, and never will (stamps rise).
        for (std::size_t s = 0; s < segments_; ++s)
          if (pending_[s].front().stamp_ns - t > limits_.tolerance_ns) ++counts_.missing[s];
        ++counts_.sets_dropped_missing;
        drop_at(t);
      }
      continue;
    }
    // Some segment has nothing pending: wait for it, within the lag (in stamp time) and the pending limit.
    if (*newest_ - t <= limits_.max_lag_ns && most <= limits_.max_pending) return;
    for (std::size_t s = 0; s < segments_; ++s)
      if (pending_[s].empty()) ++counts_.lagging[s];
    ++counts_.sets_dropped_lagging;
    drop_at(t);
  }
}

}  // namespace rehab::components
