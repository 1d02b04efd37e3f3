// Gait-cycle segmentation from the driving arm alone (the rig has no leg sensors while training).
//
//   rehab::CycleSegmenter seg(params.segmentation);
//   for (each sample) if (auto c = seg.push(t, shoulder_deg, usable)) handle(*c);   // c: a closed cycle
//
// Rule (docs/METHOD.md): centre and amplitude are the mid-point and range of the usable shoulder samples
// of the last window_s; a boundary is a rise through centre + h after a visit below centre - h, with
// h = hysteresis_fraction * amplitude. Crossings sooner than min_cycle_s after a boundary are wiggles and
// are ignored (counted as kTooShort); cycles longer than max_cycle_s, or containing a gap, are rejected.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

#include "rehab/core/params.hpp"
#include "rehab/core/sliding_extrema.hpp"

namespace rehab {

enum class CycleReject {
  kNone = 0,
  kTooShort,   // a crossing too soon after the last boundary (ignored, the cycle goes on)
  kTooLong,    // longer than max_cycle_s
  kGap,        // a missing (NaN) sample inside the cycle
  kDisturbed,  // too many rate-rejected samples inside the cycle
  kLegGap,     // calibration only: the leg has missing samples in the cycle
};
inline constexpr std::size_t kCycleRejectCount = 6;
std::string_view to_string(CycleReject reason);

struct CycleSpan {
  std::size_t begin = 0;  // sample index of the boundary that opened the cycle (counted from the first push)
  std::size_t end = 0;    // sample index of the closing boundary (exclusive)
  double t_begin = 0.0;
  double t_end = 0.0;
  CycleReject reject = CycleReject::kNone;
  double duration() const { return t_end - t_begin; }
};

class CycleSegmenter final {
 public:
  explicit CycleSegmenter(const SegmentationParams& params) : params_(params) {}

  // `usable` is false for samples the rate gate rejected; NaN values count as gaps.
  // Returns the cycle closed by this sample, accepted or rejected; wiggles are only counted.
  std::optional<CycleSpan> push(double t, double shoulder_deg, bool usable);
  std::size_t wiggles() const { return wiggles_; }
  void reset();
  // Room for `samples` usable samples in the window without allocating (the online mapper: window_s at
  // twice the calibration rate); reset() keeps it.
  void reserve_window(std::size_t samples) { window_.reserve(samples); }

 private:
  SegmentationParams params_;
  SlidingExtrema window_;  // usable shoulder samples of the last window_s
  std::size_t index_ = 0;
  double first_t_ = 0.0;
  bool started_ = false;
  bool armed_ = false;
  bool have_boundary_ = false;
  std::size_t boundary_index_ = 0;
  double boundary_t_ = 0.0;
  bool gap_in_cycle_ = false;
  std::size_t samples_in_cycle_ = 0;
  std::size_t disturbed_in_cycle_ = 0;
  std::size_t wiggles_ = 0;
};

}  // namespace rehab
