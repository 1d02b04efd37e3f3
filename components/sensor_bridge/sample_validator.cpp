#include "sample_validator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rehab/components/params.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {

std::uint64_t SampleCounts::malformed_total() const {
  std::uint64_t n = 0;
  for (std::uint64_t m : malformed) n += m;
  return n;
}

std::uint64_t SampleCounts::refused_total() const {
  return malformed_total() + duplicates + out_of_order + time_not_increasing;
}

std::vector<std::pair<std::string, std::uint64_t>> SampleCounts::named() const {
  std::vector<std::pair<std::string, std::uint64_t>> v = {
      {"samples_accepted", accepted},
      {"samples_duplicate", duplicates},
      {"samples_out_of_order", out_of_order},
      {"samples_time_not_increasing", time_not_increasing},
      {"source_sequence_gaps", source_sequence_gaps},
      {"source_samples_missing", source_samples_missing},
      {"missing_values", values_missing},
      {"values_out_of_range", values_out_of_range},
      {"source_restarts", source_restarts},
      {"datagrams_malformed", malformed_total()},
  };
  for (std::size_t e = 1; e < udp::kDecodeErrorCount; ++e)
    v.emplace_back("malformed_" + std::string(udp::to_string(static_cast<udp::DecodeError>(e))),
                   malformed[e]);
  return v;
}

SampleValidator::SampleValidator(const ChannelRanges& ranges, ValidatorLimits limits)
    : ranges_(ranges), limits_(limits) {
  for (std::size_t c = 0; c < kChannelCount; ++c)
    require(std::isfinite(ranges[c].min_deg) && std::isfinite(ranges[c].max_deg) &&
                ranges[c].min_deg < ranges[c].max_deg,
            std::string("plausible range of ") + kChannelNames[c] + ": need finite min_deg < max_deg");
  require(limits.max_seq_gap > 0, "validate.max_seq_gap must be > 0");
  require(limits.resync_after > 0, "validate.resync_after must be > 0");
}

void SampleValidator::count_malformed(udp::DecodeError error) {
  ++counts_.malformed[static_cast<std::size_t>(error)];
}

void SampleValidator::restart() {
  ++counts_.source_restarts;
  seen_ = false;
  have_time_ = false;
  refusal_streak_ = 0;
  seen_ahead_ = 0;
}

// An ordering or time refusal; after limits_.resync_after of them in a row the stream restarts on this
// sample (kAccept: the caller goes on to accept it).
SampleVerdict SampleValidator::refuse_for_order(std::uint64_t& counter, SampleVerdict verdict) {
  if (++refusal_streak_ >= limits_.resync_after) {
    restart();
    return SampleVerdict::kAccept;
  }
  ++counter;
  return verdict;
}

SampleVerdict SampleValidator::review(SourceSample& s) {
  if (seen_ && s.stream_id != stream_id_) restart();
  std::uint64_t missing = 0;
  if (seen_) {
    if (s.seq == last_seq_) {
      ++counts_.duplicates;
      return SampleVerdict::kDuplicate;
    }
    if (s.seq < last_seq_) {
      if (refuse_for_order(counts_.out_of_order, SampleVerdict::kOutOfOrder) != SampleVerdict::kAccept)
        return SampleVerdict::kOutOfOrder;
    } else if (s.seq - last_seq_ > limits_.max_seq_gap) {
      restart();
    } else if (s.seq - last_seq_ > 1) {
      const std::uint64_t between = s.seq - last_seq_ - 1;
      missing = between - std::min(between, seen_ahead_);
    }
  }
  if (have_time_ && s.time_ns <= last_time_ns_) {
    if (refuse_for_order(counts_.time_not_increasing, SampleVerdict::kTimeNotIncreasing) !=
        SampleVerdict::kAccept) {
      if (seen_ && s.seq > last_seq_) ++seen_ahead_;
      return SampleVerdict::kTimeNotIncreasing;
    }
    missing = 0;
  }
  if (missing > 0) {
    ++counts_.source_sequence_gaps;
    counts_.source_samples_missing += missing;
  }
  seen_ = true;
  stream_id_ = s.stream_id;
  last_seq_ = s.seq;
  have_time_ = true;
  last_time_ns_ = s.time_ns;
  refusal_streak_ = 0;
  seen_ahead_ = 0;
  const std::size_t channels = s.has_leg ? kChannelCount : 2;
  for (std::size_t c = 0; c < channels; ++c) check_value(s.angles_deg[c], c);
  if (s.has_healthy)
    for (std::size_t c = 0; c < kChannelCount; ++c) check_value(s.healthy_deg[c], c);
  ++counts_.accepted;
  return SampleVerdict::kAccept;
}

void SampleValidator::check_value(double& v, std::size_t channel) {
  if (std::isnan(v)) {
    ++counts_.values_missing;
  } else if (!(v >= ranges_[channel].min_deg && v <= ranges_[channel].max_deg)) {
    ++counts_.values_out_of_range;
    v = std::numeric_limits<double>::quiet_NaN();
  }
}

std::optional<std::int64_t> elapsed_ns(std::int64_t time_ns, std::int64_t origin_ns) {
  std::int64_t d = 0;
  if (__builtin_sub_overflow(time_ns, origin_ns, &d) || d < 0) return std::nullopt;
  return d;
}

ChannelRanges read_channel_ranges(Params& p) {
  ChannelRanges r{};
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const std::string base = std::string("validate.") + kChannelNames[c];
    r[c].min_deg = p.get_double(base + ".min_deg", kDefaultChannelRanges[c].min_deg, -360.0, 360.0);
    r[c].max_deg = p.get_double(base + ".max_deg", kDefaultChannelRanges[c].max_deg, -360.0, 360.0);
    require(r[c].min_deg < r[c].max_deg, "parameters " + base + ": min_deg must be < max_deg");
  }
  return r;
}

ValidatorLimits read_validator_limits(Params& p) {
  const ValidatorLimits d;
  ValidatorLimits l;
  l.max_seq_gap = static_cast<std::uint64_t>(
      p.get_int("validate.max_seq_gap", static_cast<std::int64_t>(d.max_seq_gap), 1, 1000000000));
  l.resync_after = static_cast<std::uint64_t>(
      p.get_int("validate.resync_after", static_cast<std::int64_t>(d.resync_after), 1, 1000000));
  return l;
}

}  // namespace rehab::components
