#include "latency_stats.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace rehab::bench {

double percentile_of_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) throw std::invalid_argument("percentile of no values");
  if (!(p >= 0.0 && p <= 100.0)) throw std::invalid_argument("percentile outside 0-100");
  const double rank = p / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(rank));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (rank - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

LatencySummary summarize_latencies(std::vector<double> latencies_us, std::uint64_t sent) {
  if (latencies_us.size() > sent)
    throw std::invalid_argument("more latencies (" + std::to_string(latencies_us.size()) +
                                ") than samples sent (" + std::to_string(sent) + ")");
  for (double v : latencies_us)
    if (!std::isfinite(v) || v < 0.0) throw std::invalid_argument("a latency is negative or not finite");
  LatencySummary s;
  s.sent = sent;
  s.received = latencies_us.size();
  s.lost = sent - s.received;
  if (latencies_us.empty()) return s;
  std::sort(latencies_us.begin(), latencies_us.end());
  s.late = static_cast<std::uint64_t>(
      std::count_if(latencies_us.begin(), latencies_us.end(), [](double v) { return v > 2000.0; }));
  s.too_late = static_cast<std::uint64_t>(
      std::count_if(latencies_us.begin(), latencies_us.end(), [](double v) { return v > 10000.0; }));
  s.min_us = latencies_us.front();
  s.max_us = latencies_us.back();
  s.mean_us = std::accumulate(latencies_us.begin(), latencies_us.end(), 0.0) /
              static_cast<double>(latencies_us.size());
  s.p50_us = percentile_of_sorted(latencies_us, 50.0);
  s.p90_us = percentile_of_sorted(latencies_us, 90.0);
  s.p99_us = percentile_of_sorted(latencies_us, 99.0);
  s.p999_us = percentile_of_sorted(latencies_us, 99.9);
  return s;
}

std::string to_json(const LatencySummary& s) {
  std::ostringstream o;
  o.precision(6);
  o << "{\"sent\":" << s.sent << ",\"received\":" << s.received << ",\"lost\":" << s.lost
    << ",\"late\":" << s.late << ",\"too_late\":" << s.too_late;
  const auto field = [&](const char* name, double v) {
    o << ",\"" << name << "\":";
    if (s.received == 0)
      o << "null";
    else
      o << v;
  };
  field("min_us", s.min_us);
  field("mean_us", s.mean_us);
  field("p50_us", s.p50_us);
  field("p90_us", s.p90_us);
  field("p99_us", s.p99_us);
  field("p99.9_us", s.p999_us);
  field("max_us", s.max_us);
  o << "}";
  return o.str();
}

}  // namespace rehab::bench
