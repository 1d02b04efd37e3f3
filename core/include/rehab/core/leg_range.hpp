// The range of hip and knee a model can make the mapper play, per mode: a bound computed from the model alone
// (no trial), for the plausibility check on load (the actuator's position limits, docs/SAFETY.md).
//
//   rehab::LegRange r = rehab::leg_range(model, rehab::MapperMode::kWholeCycle);
//   for (const std::string& why : rehab::leg_range_violations(r, {-30, 60}, {-5, 80})) refuse(why);
//
// What is bounded, mode by mode (core/src/restoration.cpp), for every arm input the mode accepts:
//   whole-cycle, whole-cycle-phase: the ridge's inputs are clamped to their calibration range, so its
//     coefficients are an affine image of that box; the neighbour part and the out-of-calibration fallback
//     are convex combinations of calibration cycles (or the mean curve): a bound over every arm input;
//   shape: the predicted extremes are clamped to the calibration leg range: a bound over every arm input
//     (the fallback curves included, as in whole-cycle);
//   paper, paper-timed: y' = T x + b is not clamped; the bound is over the box of calibration arm features
//     (outside it the paper's method extrapolates: the actuator's envelope is the last line);
//   baseline: the mean calibration curve.
// A curve's range over phase is taken on a grid, widened by its largest slope over the box times half the
// grid step: an upper bound, not an estimate. Hand-over blends are convex combinations of played values.
#pragma once

#include <string>
#include <vector>

#include "rehab/core/model.hpp"

namespace rehab {

struct JointRange {
  double min_deg = 0.0;
  double max_deg = 0.0;
};

struct LegRange {
  JointRange hip;
  JointRange knee;
};

// Throws InputError when the model lacks what `mode` needs (e.g. no calibration cycles for the paper box).
LegRange leg_range(const Model& model, MapperMode mode);

// One line per joint and side that `range` leaves `hip_limits` / `knee_limits`, saying by how much
// ("hip reaches 75.20 deg, 15.20 deg above its maximum 60.00 deg"); empty when it fits.
std::vector<std::string> leg_range_violations(const LegRange& range, const JointRange& hip_limits,
                                              const JointRange& knee_limits);

}  // namespace rehab
