#include "latency_stats.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace rehab::bench {
namespace {

TEST(LatencyStats, PercentilesInterpolateBetweenRanks) {
  const std::vector<double> sorted{10, 20, 30, 40, 50};
  EXPECT_DOUBLE_EQ(percentile_of_sorted(sorted, 0), 10);
  EXPECT_DOUBLE_EQ(percentile_of_sorted(sorted, 50), 30);
  EXPECT_DOUBLE_EQ(percentile_of_sorted(sorted, 100), 50);
  EXPECT_DOUBLE_EQ(percentile_of_sorted(sorted, 90), 46);  // rank 3.6
  EXPECT_THROW(percentile_of_sorted({}, 50), std::invalid_argument);
  EXPECT_THROW(percentile_of_sorted(sorted, 101), std::invalid_argument);
}

TEST(LatencyStats, CountsLateTooLateAndLost) {
  std::vector<double> us;
  for (int i = 0; i < 95; ++i) us.push_back(100.0 + i);
  us.push_back(2500);   // late
  us.push_back(12000);  // late and too late
  const LatencySummary s = summarize_latencies(us, 100);
  EXPECT_EQ(s.sent, 100u);
  EXPECT_EQ(s.received, 97u);
  EXPECT_EQ(s.lost, 3u);
  EXPECT_EQ(s.late, 2u);
  EXPECT_EQ(s.too_late, 1u);
  EXPECT_DOUBLE_EQ(s.min_us, 100);
  EXPECT_DOUBLE_EQ(s.max_us, 12000);
  EXPECT_DOUBLE_EQ(s.p50_us, 148);  // the 49th of 97 sorted values
}

TEST(LatencyStats, OrderOfInputDoesNotMatter) {
  const LatencySummary a = summarize_latencies({5, 1, 3, 2, 4}, 5);
  const LatencySummary b = summarize_latencies({1, 2, 3, 4, 5}, 5);
  EXPECT_DOUBLE_EQ(a.p50_us, b.p50_us);
  EXPECT_DOUBLE_EQ(a.p90_us, b.p90_us);
  EXPECT_DOUBLE_EQ(a.mean_us, 3);
}

TEST(LatencyStats, RefusesGarbage) {
  EXPECT_THROW(summarize_latencies({1, 2, 3}, 2), std::invalid_argument);
  EXPECT_THROW(summarize_latencies({1, -2}, 2), std::invalid_argument);
  EXPECT_THROW(summarize_latencies({std::numeric_limits<double>::quiet_NaN()}, 1), std::invalid_argument);
}

TEST(LatencyStats, NothingReceivedGivesNullPercentilesInJson) {
  const LatencySummary s = summarize_latencies({}, 10);
  EXPECT_EQ(s.lost, 10u);
  const std::string j = to_json(s);
  EXPECT_NE(j.find("\"p50_us\":null"), std::string::npos) << j;
  EXPECT_NE(j.find("\"lost\":10"), std::string::npos) << j;
  EXPECT_NE(to_json(summarize_latencies({7}, 1)).find("\"p50_us\":7"), std::string::npos);
}

}  // namespace
}  // namespace rehab::bench
