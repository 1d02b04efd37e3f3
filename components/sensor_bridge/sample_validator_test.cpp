// The sensor bridge's sample validator: each reason a sample or a value is refused, counted under its name.
#include "sample_validator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "rehab/components/params.hpp"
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

TEST(SampleValidator, HealthyPairIsCheckedAgainstTheSameRangesWhenPresent) {
  SampleValidator v(kRanges);
  SourceSample s = sample(0, 0);
  s.healthy_deg = {10.0, 500.0, std::nan(""), 20.0};  // not present: not looked at
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(v.counts().values_out_of_range, 0u);
  EXPECT_EQ(v.counts().values_missing, 0u);
  s = sample(1, 10);
  s.has_healthy = true;
  s.healthy_deg = {10.0, 170.0, std::nan(""), 20.0};  // elbow beyond 160: the elbow's range applies
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(s.healthy_deg[0], 10.0);
  EXPECT_TRUE(std::isnan(s.healthy_deg[1]));
  EXPECT_EQ(s.healthy_deg[3], 20.0);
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

TEST(SampleValidator, ATimeRefusedSampleDoesNotMoveTheHistory) {
  SampleValidator v(kRanges);
  SourceSample s = sample(5, 100);
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(6, 50);  // time goes back: refused
  EXPECT_EQ(v.review(s), SampleVerdict::kTimeNotIncreasing);
  s = sample(6, 110);  // the real sample 6: not a duplicate of the refused one
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(v.counts().source_sequence_gaps, 0u);
}

// Before the fix one well-formed stray datagram with a very high seq refused every later real sample and
// added ~2^62 to source_samples_missing.
TEST(SampleValidator, AStrayHighSeqCostsAtMostResyncAfterSamples) {
  const ValidatorLimits limits{1000, 5};
  SampleValidator v(kRanges, limits);
  std::int64_t t = 0;
  for (std::uint64_t q = 0; q < 10; ++q) {
    SourceSample s = sample(q, t += 10);
    ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  }
  SourceSample stray = sample(std::uint64_t{1} << 62, t += 10);
  EXPECT_EQ(v.review(stray), SampleVerdict::kAccept);  // a jump beyond max_seq_gap: a restart
  EXPECT_EQ(v.counts().source_restarts, 1u);
  std::size_t refused = 0;
  for (std::uint64_t q = 10; q < 100; ++q) {
    SourceSample s = sample(q, t += 10);
    if (v.review(s) != SampleVerdict::kAccept) {
      ++refused;
      EXPECT_LT(q, 10 + limits.resync_after) << "the stream did not recover";
    }
  }
  EXPECT_EQ(refused, limits.resync_after - 1);
  EXPECT_EQ(v.counts().out_of_order, limits.resync_after - 1);
  EXPECT_EQ(v.counts().source_restarts, 2u);
  EXPECT_EQ(v.counts().source_samples_missing, 0u);
  EXPECT_EQ(v.counts().source_sequence_gaps, 0u);
}

TEST(SampleValidator, AStrayHighTimeCostsAtMostResyncAfterSamples) {
  const ValidatorLimits limits{1000, 5};
  SampleValidator v(kRanges, limits);
  for (std::uint64_t q = 0; q < 10; ++q) {
    SourceSample s = sample(q, static_cast<std::int64_t>(q) * 10);
    ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  }
  SourceSample stray = sample(10, std::int64_t{1} << 62);
  EXPECT_EQ(v.review(stray), SampleVerdict::kAccept);  // in order, its time cannot be judged yet
  std::size_t refused = 0;
  for (std::uint64_t q = 11; q < 100; ++q) {
    SourceSample s = sample(q, static_cast<std::int64_t>(q) * 10);
    if (v.review(s) != SampleVerdict::kAccept) ++refused;
  }
  EXPECT_EQ(refused, limits.resync_after - 1);
  EXPECT_EQ(v.counts().time_not_increasing, limits.resync_after - 1);
  EXPECT_EQ(v.counts().source_restarts, 1u);
  EXPECT_EQ(v.counts().source_samples_missing, 0u);
}

TEST(SampleValidator, ASenderRestartedWithTheSameStreamIdIsResynced) {
  SampleValidator v(kRanges);  // default limits
  const ValidatorLimits limits;
  for (std::uint64_t q = 0; q < 200; ++q) {
    SourceSample s = sample(5000 + q, static_cast<std::int64_t>(q) * 10000000 + 1000000000);
    ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  }
  // The same stream_id, seq and clock from 0 again.
  std::uint64_t accepted = 0;
  for (std::uint64_t q = 0; q < 500; ++q) {
    SourceSample s = sample(q, static_cast<std::int64_t>(q) * 10000000);
    accepted += v.review(s) == SampleVerdict::kAccept;
  }
  EXPECT_EQ(accepted, 500 - (limits.resync_after - 1));
  EXPECT_EQ(v.counts().source_restarts, 1u);
  EXPECT_EQ(v.counts().source_samples_missing, 0u);
}

TEST(SampleValidator, ASeqJumpBeyondMaxSeqGapIsARestartNotMissingSamples) {
  SampleValidator v(kRanges, ValidatorLimits{1000, 50});
  SourceSample s = sample(0, 0);
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  s = sample(1000, 10);  // 999 lost: within the bound
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(v.counts().source_samples_missing, 999u);
  s = sample(2001, 20);  // 1000 lost: beyond it
  EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  EXPECT_EQ(v.counts().source_samples_missing, 999u);
  EXPECT_EQ(v.counts().source_sequence_gaps, 1u);
  EXPECT_EQ(v.counts().source_restarts, 1u);
}

TEST(SampleValidator, AnAcceptedSampleEndsARefusalStreak) {
  SampleValidator v(kRanges, ValidatorLimits{1000, 3});
  SourceSample s = sample(10, 100);
  ASSERT_EQ(v.review(s), SampleVerdict::kAccept);
  for (std::uint64_t round = 0; round < 5; ++round) {
    for (int k = 0; k < 2; ++k) {  // two late ones, then the next in order: never three in a row
      s = sample(1, 1);
      EXPECT_EQ(v.review(s), SampleVerdict::kOutOfOrder);
    }
    s = sample(11 + round, 110 + static_cast<std::int64_t>(round) * 10);
    EXPECT_EQ(v.review(s), SampleVerdict::kAccept);
  }
  EXPECT_EQ(v.counts().source_restarts, 0u);
  EXPECT_EQ(v.counts().out_of_order, 10u);
}

TEST(SampleValidator, ElapsedTimeNeverOverflows) {
  constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min();
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  EXPECT_EQ(elapsed_ns(150, 100), std::optional<std::int64_t>(50));
  EXPECT_EQ(elapsed_ns(100, 100), std::optional<std::int64_t>(0));
  EXPECT_EQ(elapsed_ns(99, 100), std::nullopt);
  EXPECT_EQ(elapsed_ns(kMax, kMin), std::nullopt);  // 2^64 - 1: does not fit
  EXPECT_EQ(elapsed_ns(kMax, -1), std::nullopt);
  EXPECT_EQ(elapsed_ns(kMin, kMax), std::nullopt);
  EXPECT_EQ(elapsed_ns(kMax, 0), std::optional<std::int64_t>(kMax));
  EXPECT_EQ(elapsed_ns(0, kMin + 1), std::optional<std::int64_t>(kMax));
}

TEST(SampleValidator, TheParamsFileHoldsTheDefaults) {
  Params p = Params::from_yaml_file(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/sensor_bridge.params.yaml",
                                    "sensor_bridge");
  const ChannelRanges r = read_channel_ranges(p);
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    EXPECT_EQ(r[c].min_deg, kDefaultChannelRanges[c].min_deg) << kChannelNames[c];
    EXPECT_EQ(r[c].max_deg, kDefaultChannelRanges[c].max_deg) << kChannelNames[c];
    EXPECT_TRUE(p.has(std::string("validate.") + kChannelNames[c] + ".min_deg")) << kChannelNames[c];
  }
  const ValidatorLimits l = read_validator_limits(p);
  EXPECT_EQ(l.max_seq_gap, ValidatorLimits{}.max_seq_gap);
  EXPECT_EQ(l.resync_after, ValidatorLimits{}.resync_after);
  EXPECT_TRUE(p.has("validate.max_seq_gap") && p.has("validate.resync_after"));
}

TEST(SampleValidator, BadParamsAreInputErrorsNamingThem) {
  Params p;
  p.set("validate.hip.min_deg", "100", "--param");
  p.set("validate.hip.max_deg", "50", "--param");
  try {
    (void)read_channel_ranges(p);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("validate.hip"), std::string::npos) << e.what();
  }
  Params q;
  q.set("validate.resync_after", "0", "--param");
  EXPECT_THROW((void)read_validator_limits(q), InputError);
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
