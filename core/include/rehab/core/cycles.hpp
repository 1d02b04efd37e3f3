// Batch cycle extraction over a whole trial: the same gates, segmenter and feature functions the online
// mapper runs sample by sample, here in one pass. Calibration uses it for the arm and the leg; the
// evaluator uses it for the real leg it scores against.
//
//   auto cycles = rehab::extract_cycles(trial, params, bounds);
//   for (const auto& c : cycles) if (c.span.reject == rehab::CycleReject::kNone) use(c.arm, c.leg);
#pragma once

#include <array>
#include <vector>

#include "rehab/core/features.hpp"
#include "rehab/core/params.hpp"
#include "rehab/core/rate_filter.hpp"
#include "rehab/core/segmentation.hpp"
#include "rehab/core/trial.hpp"

namespace rehab {

struct CycleRecord {
  CycleSpan span;
  Extremes arm;
  Extremes leg;  // valid when leg_valid
  bool leg_valid = false;
  Eigen::VectorXd hip_curve;  // time-normalised leg curves (reference.curve_samples points)
  Eigen::VectorXd knee_curve;
  Eigen::VectorXd shoulder_curve;  // time-normalised arm curves of accepted cycles
  Eigen::VectorXd elbow_curve;
};

// Per-sample usable masks of all four channels (rate gate + NaN).
std::array<std::vector<unsigned char>, kChannelCount> usable_masks(
    const Trial& trial, const std::array<RateBounds, kChannelCount>& bounds, const RateFilterParams& params);

// Every closed cycle, accepted or rejected. With `with_leg`, accepted cycles whose leg has gaps are
// rejected as kLegGap and the rest get leg features and curves.
// `wiggles`, when given, gets the number of crossings ignored as too soon (kTooShort).
std::vector<CycleRecord> extract_cycles(const Trial& trial, const MethodParams& params,
                                        const std::array<RateBounds, kChannelCount>& bounds, bool with_leg,
                                        std::size_t* wiggles = nullptr);

// Arm features of the samples [begin, end) given their masks (shared by batch and online paths).
Extremes arm_extremes(const double* shoulder, const unsigned char* shoulder_ok, const double* elbow,
                      const unsigned char* elbow_ok, std::size_t size, int smoothing_samples);

}  // namespace rehab
