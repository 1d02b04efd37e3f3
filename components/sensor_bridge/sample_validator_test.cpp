// The sensor bridge's sample validator: each reason a sample or a value is refused, counted under its name.
#include "sample_validator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

const ChannelRanges kRanges = {{{-90.0, 180.0}, {-10.0, 160.0}, {-40.0, 120.0}, {-10.0, 130.0}}};

SourceSample sample(std::uint64_t seq, std::int64_t time_ns, double shoulder = 10.0, double elbow = 20.0) {
  SourceSample s;
  s.stream_id = 1;
  s.seq = seq;
  s.time_ns = time_ns;
  s.angles_deg = {shoulder, elbow, 30.0, 40.0};
  return s;
}

std::map<std::string, std::uint64_t> named(const SampleValidator& v) {
  std::map<std::string, std::uint64_t> m;
  for (const auto& [k, n] : v.counts().named()) m[k] = n;
  return m;
}

TEST(SampleValidator, ACleanStreamIsAcceptedUnchanged) {
  SampleValidator v(kRanges);
  for (std::uint64_t i = 0; i < 100; ++i) {
    SourceSample s = sample(1000 + i, static_cast<std::int64_t>(i) * 10000000);
    ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
    EXPECT_EQ(s.angles_deg[0], 10.0);
  }
  EXPECT_EQ(v.counts().accepted, 100u);
  EXPECT_EQ(v.counts().refused_total(), 0u);
  for (const auto& [k, n] : v.counts().named())
    if (k != "samples_accepted") {
      EXPECT_EQ(n, 0u) << k;
    }
}

TEST(SampleValidator, DuplicatesOutOfOrderAndTimeGoingBackAreRefusedByName) {
  SampleValidator v(kRanges);
  SourceSample s = sample(5, 100);
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(5, 100);
  EXPECT_EQ(v.review(s), SampleVerdict::kDuplicate);
  s = sample(3, 200);
  EXPECT_EQ(v.review(s), SampleVerdict::kOutOfOrder);
  s = sample(6, 50);  // seq moves on, time goes back
  EXPECT_EQ(v.review(s), SampleVerdict::kTimeNotIncreasing);
  s = sample(7, 100);  // time equal to the last accepted one
  EXPECT_EQ(v.review(s), SampleVerdict::kTimeNotIncreasing);
  s = sample(8, 300);  // the refused 6 and 7 were seen: no gap
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  const auto m = named(v);
  EXPECT_EQ(m.at("samples_duplicate"), 1u);
  EXPECT_EQ(m.at("samples_out_of_order"), 1u);
  EXPECT_EQ(m.at("samples_time_not_increasing"), 2u);
  EXPECT_EQ(m.at("source_sequence_gaps"), 0u);
  EXPECT_EQ(m.at("samples_accepted"), 2u);
  EXPECT_EQ(v.counts().refused_total(), 4u);
}

TEST(SampleValidator, SequenceGapsCountTheMissingAndKeepTheSample) {
  SampleValidator v(kRanges);
  SourceSample s = sample(0, 0);
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(4, 40);
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(5, 50);
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(15, 150);
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(v.counts().source_sequence_gaps, 2u);
  EXPECT_EQ(v.counts().source_samples_missing, 3u + 9u);
}

TEST(SampleValidator, NaNTravelsAndOutOfRangeBecomesNaN) {
  SampleValidator v(kRanges);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SourceSample s = sample(0, 0, nan, 20.0);
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_TRUE(std::isnan(s.angles_deg[0]));
  EXPECT_EQ(s.angles_deg[1], 20.0);
  s = sample(1, 10, 10.0, 170.0);  // elbow beyond 160
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(s.angles_deg[0], 10.0);
  EXPECT_TRUE(std::isnan(s.angles_deg[1]));
  s = sample(2, 20, -std::numeric_limits<double>::infinity(), -10.0);  // -10 is the bound itself: kept
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_TRUE(std::isnan(s.angles_deg[0]));
  EXPECT_EQ(s.angles_deg[1], -10.0);
  EXPECT_EQ(v.counts().values_missing, 1u);
  EXPECT_EQ(v.counts().values_out_of_range, 2u);
}

TEST(SampleValidator, LegValuesAreCheckedOnlyWhenPresent) {
  SampleValidator v(kRanges);
  SourceSample s = sample(0, 0);
  s.angles_deg[3] = 500.0;
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(v.counts().values_out_of_range, 0u);
  s = sample(1, 10);
  s.has_leg = true;
  s.angles_deg[3] = 500.0;
  s.angles_deg[2] = std::nan("");
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_TRUE(std::isnan(s.angles_deg[3]));
  EXPECT_EQ(v.counts().values_out_of_range, 1u);
  EXPECT_EQ(v.counts().values_missing, 1u);
}

TEST(SampleValidator, ANewStreamIdIsARestartNotAGapOrAGoingBack) {
  SampleValidator v(kRanges);
  SourceSample s = sample(500, 5000);
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(0, 0);
  s.stream_id = 2;
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(1, 10);
  s.stream_id = 2;
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(v.counts().source_restarts, 1u);
  EXPECT_EQ(v.counts().refused_total(), 0u);
  EXPECT_EQ(v.counts().source_sequence_gaps, 0u);
}

TEST(SampleValidator, MalformedDatagramsAreCountedByDecodeError) {
  SampleValidator v(kRanges);
  v.count_malformed(udp::DecodeError::kBadMagic);
  v.count_malformed(udp::DecodeError::kBadMagic);
  v.count_malformed(udp::DecodeError::kTooShort);
  const auto m = named(v);
  EXPECT_EQ(m.at("malformed_bad_magic"), 2u);
  EXPECT_EQ(m.at("malformed_too_short"), 1u);
  EXPECT_EQ(m.at("malformed_bad_length"), 0u);
  EXPECT_EQ(m.at("datagrams_malformed"), 3u);
  EXPECT_EQ(m.count("malformed_none"), 0u);
  EXPECT_EQ(v.counts().refused_total(), 3u);
}

TEST(SampleValidator, RejectsInconsistentRanges) {
  ChannelRanges r = kRanges;
  r[2] = {50.0, 10.0};
  EXPECT_THROW(SampleValidator{r}, InputError);
  r[2] = {0.0, std::numeric_limits<double>::infinity()};
  EXPECT_THROW(SampleValidator{r}, InputError);
}

}  // namespace
}  // namespace rehab::components
