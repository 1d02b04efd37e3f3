// Latency statistics as ROS 2 benchmark suites report them: percentiles of the one-way latencies of a run,
// and the samples that came late (> 2 ms), too late (> 10 ms) or not at all. Pure: no clock, no I/O.
//
//   std::vector<double> us = ...;                       // one entry per sample that arrived, microseconds
//   const LatencySummary s = summarize_latencies(us, /*sent=*/1000);
//   std::cout << s.p50_us << " " << s.p99_us << " lost " << s.lost << "\n";
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rehab::bench {

struct LatencySummary {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t lost = 0;      // sent - received
  std::uint64_t late = 0;      // > 2 ms
  std::uint64_t too_late = 0;  // > 10 ms
  double min_us = 0, mean_us = 0, p50_us = 0, p90_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
};

// Percentile p in [0, 100] of `sorted` (ascending, non-empty), linearly interpolated between ranks.
double percentile_of_sorted(const std::vector<double>& sorted, double p);

// `latencies_us` holds one finite, non-negative value per received sample; `sent` >= its size. A bad
// input is an std::invalid_argument naming it: a benchmark must not print a figure made of garbage.
LatencySummary summarize_latencies(std::vector<double> latencies_us, std::uint64_t sent);

// One JSON object: {"sent":..,"received":..,"lost":..,"late":..,"too_late":..,"min_us":..,...}; the
// percentiles are null when nothing arrived.
std::string to_json(const LatencySummary& s);

}  // namespace rehab::bench
