// The one check every sensor-bridge sample goes through, whatever its source (file replay or UDP datagrams,
// docs/UDP.md): each reason a sample or a value is refused is counted by name for the diagnostics. Pure: no
// clock, no I/O.
//
//   rehab::components::SampleValidator v(read_channel_ranges(params), read_validator_limits(params));
//   SourceSample s{stream_id, seq, time_ns, {shoulder, elbow, hip, knee}, has_leg};
//   if (v.review(s) == SampleVerdict::kAccept) publish(s);   // out-of-range values are now NaN
//   for (auto& [name, count] : v.counts().named()) ...
//
// Rules (in this order). "Last" is always the last ACCEPTED sample: a refused sample never moves the
// history, so one stray datagram cannot lock out the real stream that follows it.
//   - a new stream_id (the sender restarted) starts over: no seq or time history (counted in
//   source_restarts);
//   - seq equal to the last one: duplicate, refused; seq behind it: out of order, refused;
//   - seq ahead by more than limits.max_seq_gap: a restart too (a sender that came back with the same
//     stream_id, or a stray datagram): history starts over at this sample, counted in source_restarts, not
//     as missing samples;
//   - seq ahead by more than one: the samples between are lost at the source (source_sequence_gaps +1,
//     source_samples_missing + how many); the sample itself goes on;
//   - time not after the last accepted sample's time: refused (time_not_increasing); its seq counts as
//     seen, so it is not reported missing as well;
//   - limits.resync_after consecutive out-of-order / time refusals: a restart (source_restarts): the stream
//     resyncs on the current sample, which is accepted, so that a stray high seq or time_ns, or a sender
//     restarted with the same stream_id, costs at most that many samples, never the rest of the stream;
//   - accepted: a NaN value is a missing sample and travels as NaN (values_missing), as file replay and the
//     offline evaluator treat mocap gaps; a finite value outside its channel's plausible range, or an
//     infinite one, becomes NaN too (values_out_of_range): a gap, never a made-up number.
// Malformed datagrams never become samples; the bridge counts them here by decode error (count_malformed).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rehab/components/udp_datagram.hpp"
#include "rehab/core/trial.hpp"

namespace rehab::components {

struct AngleRange {
  double min_deg = -180.0;
  double max_deg = 180.0;
};
using ChannelRanges = std::array<AngleRange, kChannelCount>;  // shoulder, elbow, hip, knee

// The plausible ranges the sensor bridge uses when validate.<joint>.* is not set; the same numbers are
// written out in components/config/sensor_bridge.params.yaml (a unit test keeps the two equal).
inline constexpr ChannelRanges kDefaultChannelRanges = {
    {{-180.0, 180.0}, {-90.0, 180.0}, {-90.0, 150.0}, {-90.0, 180.0}}};

struct ValidatorLimits {
  std::uint64_t max_seq_gap = 1000;  // a larger jump of seq is a restart, not lost samples
  std::uint64_t resync_after = 50;   // this many consecutive ordering / time refusals: a restart
};

struct SourceSample {
  std::uint32_t stream_id = 0;
  std::uint64_t seq = 0;
  std::int64_t time_ns = 0;
  std::array<double, kChannelCount> angles_deg{};  // shoulder, elbow, hip, knee; NaN: missing
  bool has_leg = false;                            // hip and knee present
  // The healthy pair (replay.publish_healthy): other shoulder, elbow, healthy hip, knee; checked against the
  // same ranges as angles_deg, channel by channel.
  std::array<double, kChannelCount> healthy_deg{};
  bool has_healthy = false;
};

enum class SampleVerdict : std::uint8_t { kAccept, kDuplicate, kOutOfOrder, kTimeNotIncreasing };

struct SampleCounts {
  std::uint64_t accepted = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t time_not_increasing = 0;
  std::uint64_t source_sequence_gaps = 0;
  std::uint64_t source_samples_missing = 0;
  std::uint64_t values_missing = 0;
  std::uint64_t values_out_of_range = 0;
  std::uint64_t source_restarts = 0;
  std::array<std::uint64_t, udp::kDecodeErrorCount> malformed{};  // by udp::DecodeError

  std::uint64_t malformed_total() const;
  std::uint64_t refused_total() const;  // malformed + duplicates + out of order + time not increasing
  // Every counter with its diagnostics key ("samples_duplicate", "malformed_bad_magic", ...), fixed order.
  std::vector<std::pair<std::string, std::uint64_t>> named() const;
};

class SampleValidator final {
 public:
  // Throws InputError when a range is not finite with min < max, or a limit is 0.
  explicit SampleValidator(const ChannelRanges& ranges, ValidatorLimits limits = {});

  SampleVerdict review(SourceSample& sample);
  void count_malformed(udp::DecodeError error);
  const SampleCounts& counts() const { return counts_; }

 private:
  void restart();
  // NaN: counted missing; outside the channel's range: counted and made NaN.
  void check_value(double& v, std::size_t channel);
  SampleVerdict refuse_for_order(std::uint64_t& counter, SampleVerdict verdict);

  ChannelRanges ranges_;
  ValidatorLimits limits_;
  SampleCounts counts_;
  std::uint64_t refusal_streak_ = 0;  // consecutive out-of-order / time refusals
  std::uint64_t seen_ahead_ = 0;      // time-refused samples with seq ahead of the last accepted one
  bool seen_ = false;                 // a sample of the current stream was reviewed
  std::uint32_t stream_id_ = 0;
  std::uint64_t last_seq_ = 0;
  bool have_time_ = false;
  std::int64_t last_time_ns_ = 0;
};

// time_ns - origin_ns when that is >= 0 and fits an int64, else nullopt. Both come from the sender (any
// int64), so the difference is computed without overflow.
std::optional<std::int64_t> elapsed_ns(std::int64_t time_ns, std::int64_t origin_ns);

class Params;
// validate.<joint>.min_deg / max_deg (defaults kDefaultChannelRanges); InputError naming the parameter.
ChannelRanges read_channel_ranges(Params& p);
// validate.max_seq_gap, validate.resync_after (defaults ValidatorLimits{}).
ValidatorLimits read_validator_limits(Params& p);

}  // namespace rehab::components
