#include "rehab/core/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace rehab {

std::string_view to_string(CycleReject reason) {
  switch (reason) {
    case CycleReject::kNone:
      return "accepted";
    case CycleReject::kTooShort:
      return "too_short";
    case CycleReject::kTooLong:
      return "too_long";
    case CycleReject::kGap:
      return "gap";
    case CycleReject::kDisturbed:
      return "disturbed";
    case CycleReject::kLegGap:
      return "leg_gap";
  }
  return "unknown";
}

void CycleSegmenter::reset() {
  SlidingExtrema window = std::move(window_);  // keeps its grown buffers: no allocation after a reset
  window.clear();
  *this = CycleSegmenter(params_);
  window_ = std::move(window);
}

std::optional<CycleSpan> CycleSegmenter::push(double t, double shoulder_deg, bool usable) {
  const std::size_t index = index_++;
  if (!started_) {
    started_ = true;
    first_t_ = t;
  }
  const bool is_gap = !std::isfinite(shoulder_deg);
  if (have_boundary_) {
    ++samples_in_cycle_;
    if (is_gap) gap_in_cycle_ = true;
    if (!usable && !is_gap) ++disturbed_in_cycle_;
  }
  if (is_gap || !usable) return std::nullopt;

  window_.push(t, shoulder_deg);
  window_.expire_before(t - params_.window_s);
  if (t - first_t_ < params_.warmup_s) return std::nullopt;

  const double lo = window_.min(), hi = window_.max();
  const double amplitude = hi - lo;
  if (amplitude < params_.min_amplitude_deg) {
    armed_ = false;  // an arm held still must swing through the whole band again
    return std::nullopt;
  }
  const double centre = 0.5 * (hi + lo);
  const double h = params_.hysteresis_fraction * amplitude;
  if (shoulder_deg < centre - h) {
    armed_ = true;
    return std::nullopt;
  }
  if (!armed_ || shoulder_deg <= centre + h) return std::nullopt;

  armed_ = false;
  if (!have_boundary_) {
    have_boundary_ = true;
    boundary_index_ = index;
    boundary_t_ = t;
    samples_in_cycle_ = 1;  // the boundary sample opens the cycle
    disturbed_in_cycle_ = 0;
    gap_in_cycle_ = false;
    return std::nullopt;
  }
  if (t - boundary_t_ < params_.min_cycle_s) {
    ++wiggles_;
    return std::nullopt;
  }
  CycleSpan span{boundary_index_, index, boundary_t_, t, CycleReject::kNone};
  if (span.duration() > params_.max_cycle_s) {
    span.reject = CycleReject::kTooLong;
  } else if (gap_in_cycle_) {
    span.reject = CycleReject::kGap;
  } else if (samples_in_cycle_ > 0 &&
             static_cast<double>(disturbed_in_cycle_) >
                 params_.max_disturbed_fraction * static_cast<double>(samples_in_cycle_)) {
    span.reject = CycleReject::kDisturbed;
  }
  boundary_index_ = index;
  boundary_t_ = t;
  samples_in_cycle_ = 1;
  disturbed_in_cycle_ = 0;
  gap_in_cycle_ = false;
  return span;
}

}  // namespace rehab
