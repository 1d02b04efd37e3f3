// The sensor bridge's imu source (source.kind imu): one sample set per instant from per-segment IMU topics
// that arrive separately, by header stamp. Pure: no clock, no DDS, no exceptions after construction.
//
//   rehab::components::ImuTimeAligner aligner(3, {4'000'000, 100'000'000, 1000});  // thorax, arm, forearm
//   std::vector<rehab::components::ImuTimeAligner::Set> sets;
//   aligner.push(1, stamp_ns, sample, sets);    // appends every set completed by this sample
//
// A set is complete when every segment has a sample within `tolerance_ns` after the oldest pending stamp
// (the set's stamp). A set that cannot complete is dropped, counted by reason, never waited on forever:
//   missing   a segment's next sample is already later than the set (that segment skipped this instant)
//   lagging   a segment has nothing pending while the newest stamp of any segment is more than
//             `max_lag_ns` past the set (that segment is late or silent: counted per segment), or more than
//             `max_pending` samples wait on one segment
// A sample whose stamp is not after its segment's previous one is refused (out_of_order, per segment).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "rehab/imu/kinematics/imu_types.hpp"

namespace rehab::components {

struct AlignerLimits {
  std::int64_t tolerance_ns = 4'000'000;  // half a period at 100 Hz plus jitter
  std::int64_t max_lag_ns = 100'000'000;
  std::size_t max_pending = 1000;
};

class ImuTimeAligner final {
 public:
  struct Set {
    std::int64_t stamp_ns = 0;                  // the earliest stamp of the set
    imu::SegmentArray<imu::ImuSample> samples;  // [0, segments) filled
  };
  struct Counts {
    std::array<std::uint64_t, imu::kImuSegmentCount> samples{}, out_of_order{}, lagging{}, missing{};
    std::uint64_t sets_complete = 0, sets_dropped_missing = 0, sets_dropped_lagging = 0;
  };

  // `segments`: how many of the first segments of imu::kImuSegments take part (3: the arm, 6: with the leg).
  // Throws InputError when segments is not 1..6 or the limits are not positive.
  ImuTimeAligner(std::size_t segments, const AlignerLimits& limits);

  void push(std::size_t segment, std::int64_t stamp_ns, const imu::ImuSample& sample, std::vector<Set>& out);
  const Counts& counts() const { return counts_; }
  std::size_t segments() const { return segments_; }

 private:
  struct Pending {
    std::int64_t stamp_ns;
    imu::ImuSample sample;
  };
  void drain(std::vector<Set>& out);
  // Pops every head within tolerance of `t`: the set at `t` is given up.
  void drop_at(std::int64_t t);

  std::size_t segments_;
  AlignerLimits limits_;
  std::array<std::deque<Pending>, imu::kImuSegmentCount> pending_;
  std::array<std::optional<std::int64_t>, imu::kImuSegmentCount> last_;
  std::optional<std::int64_t> newest_;
  Counts counts_;
};

}  // namespace rehab::components
