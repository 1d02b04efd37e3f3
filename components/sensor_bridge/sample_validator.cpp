#include "sample_validator.hpp"

#include <cmath>
#include <limits>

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

SampleValidator::SampleValidator(const ChannelRanges& ranges) : ranges_(ranges) {
  for (std::size_t c = 0; c < kChannelCount; ++c)
    require(std::isfinite(ranges[c].min_deg) && std::isfinite(ranges[c].max_deg) &&
                ranges[c].min_deg < ranges[c].max_deg,
            std::string("plausible range of ") + kChannelNames[c] + ": need finite min_deg < max_deg");
}

void SampleValidator::count_malformed(udp::DecodeError error) {
  ++counts_.malformed[static_cast<std::size_t>(error)];
}

SampleVerdict SampleValidator::review(SourceSample& s) {
  if (seen_ && s.stream_id != stream_id_) {
    ++counts_.source_restarts;
    seen_ = false;
    have_time_ = false;
  }
  if (seen_) {
    if (s.seq == last_seq_) {
      ++counts_.duplicates;
      return SampleVerdict::kDuplicate;
    }
    if (s.seq < last_seq_) {
      ++counts_.out_of_order;
      return SampleVerdict::kOutOfOrder;
    }
    if (s.seq - last_seq_ > 1) {
      ++counts_.source_sequence_gaps;
      counts_.source_samples_missing += s.seq - last_seq_ - 1;
    }
  }
  seen_ = true;
  stream_id_ = s.stream_id;
  last_seq_ = s.seq;
  if (have_time_ && s.time_ns <= last_time_ns_) {
    ++counts_.time_not_increasing;
    return SampleVerdict::kTimeNotIncreasing;
  }
  have_time_ = true;
  last_time_ns_ = s.time_ns;
  const std::size_t channels = s.has_leg ? kChannelCount : 2;
  for (std::size_t c = 0; c < channels; ++c) {
    double& v = s.angles_deg[c];
    if (std::isnan(v)) {
      ++counts_.values_missing;
    } else if (!(v >= ranges_[c].min_deg && v <= ranges_[c].max_deg)) {
      ++counts_.values_out_of_range;
      v = std::numeric_limits<double>::quiet_NaN();
    }
  }
  ++counts_.accepted;
  return SampleVerdict::kAccept;
}

}  // namespace rehab::components
