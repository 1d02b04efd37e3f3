// The sequence audit of a recorded topic: the rig's sample streams number their samples `seq=<n>` in
// header.frame_id (docs/TOPICS.md), so a recorder can tell whether it lost any. Pure, no DDS.
//
//   rehab::bag::SeqAudit audit("/rehab/arm/joint_states");
//   audit.add(rehab::components::parse_seq_frame_id(frame_id));   // per received sample
//   if (audit.lost_any()) ...                                      // gaps between the first and last seq
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace rehab::bag {

class SeqAudit final {
 public:
  explicit SeqAudit(std::string topic) : topic_(std::move(topic)) {}

  // One received sample: its seq, or nullopt when its frame_id carries none.
  void add(std::optional<std::uint64_t> seq);
  // Samples the middleware reported lost (DDS SampleLost), counted as lost too.
  void set_middleware_lost(std::uint64_t n) { middleware_lost_ = n; }

  const std::string& topic() const { return topic_; }
  std::uint64_t received() const { return received_; }
  std::uint64_t numbered() const { return numbered_; }  // received with a seq
  std::optional<std::uint64_t> first() const { return numbered_ ? std::optional(first_) : std::nullopt; }
  std::optional<std::uint64_t> last() const { return numbered_ ? std::optional(max_) : std::nullopt; }
  // Seqs between the first and the highest received that never arrived.
  std::uint64_t missing() const { return missing_count_; }
  std::uint64_t duplicates() const { return duplicates_; }
  std::uint64_t out_of_order() const { return out_of_order_; }  // arrived after a higher seq
  std::uint64_t middleware_lost() const { return middleware_lost_; }
  bool lost_any() const { return missing() > 0 || middleware_lost_ > 0; }

  // YAML block (a map under "- topic: ...") for audit.yaml, and one line for the terminal.
  std::string yaml() const;
  std::string line() const;

 private:
  std::string topic_;
  std::uint64_t received_ = 0, numbered_ = 0, duplicates_ = 0, out_of_order_ = 0, middleware_lost_ = 0;
  std::uint64_t first_ = 0, max_ = 0;
  // O(gaps) state, not O(samples): the seqs in [first_, max_] not received yet, as disjoint closed ranges
  // (lo -> hi). A late sample fills (splits) its range; a seq in no range is a duplicate.
  std::map<std::uint64_t, std::uint64_t> missing_;
  std::uint64_t missing_count_ = 0;
  void add_missing(std::uint64_t lo, std::uint64_t hi);  // [lo, hi], lo <= hi
  bool fill(std::uint64_t seq);                          // true when seq was missing
};

}  // namespace rehab::bag
