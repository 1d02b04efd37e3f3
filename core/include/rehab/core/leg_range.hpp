// The range of hip and knee a model can make the mapper play, per mode: a bound computed from the model alone
// (no trial), for the plausibility check on load (the actuator's position limits, docs/SAFETY.md).
//
//   rehab::LegRange r = rehab::leg_range(model, rehab::MapperMode::kWholeCycle);
//   for (const std::string& why : rehab::leg_range_violations(r, {-30, 60}, {-5, 80})) refuse(why);
//
// Over the calibration range: the convex hull of the calibration cycles' inputs. For the linear parts the
// bound is exact and cheap (a linear function peaks at a vertex: at a calibration cycle); the box of the
// inputs' ranges is far looser (its corners combine extremes no cycle showed). Mode by mode
// (core/src/restoration.cpp):
//   whole-cycle, whole-cycle-phase: the ridge's coefficients are affine in the standardised inputs (over the
//     stored calibration inputs; over their clamp box when none are stored); the neighbour part and the
//     out-of-calibration fallback are convex combinations of calibration cycles (or the mean curve), and the
//     unlike-walker guard a convex combination of that curve and the mean curve;
//   shape: y' = T x + b clamped to the calibration leg range (monotone: extreme at a calibration cycle), the
//     mean curve mapped through it; with the fallback curves, as in whole-cycle;
//   paper, paper-timed: y' = T x + b, weights a = R^-1 y', curve sum a_k f_k: affine in x;
//   baseline: the mean calibration curve.
// Beyond the calibration range the whole-cycle inputs are clamped to their box, the paper's method
// extrapolates: the actuator's motion envelope is the last line. A curve's range over phase is taken on a
// grid, widened by its largest slope times half the grid step: a bound, not an estimate. Hand-over blends
// are convex combinations of the old and new curves or of the held value (docs/METHOD.md §10: only a seed's
// or a cut-short blend's slope, carried on for at most one blend, can reach past them).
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

// A blend (Model::blend): the same mix of the self and prior ranges, a bound on what it plays.
// Throws InputError when the model lacks what `mode` needs (e.g. no calibration cycles for the paper box).
LegRange leg_range(const Model& model, MapperMode mode);

// One line per joint and side that `range` leaves `hip_limits` / `knee_limits`, saying by how much
// ("hip reaches 75.20 deg, 15.20 deg above its maximum 60.00 deg"); empty when it fits.
std::vector<std::string> leg_range_violations(const LegRange& range, const JointRange& hip_limits,
                                              const JointRange& knee_limits);

// Empty when the leg range of `model` in `mode` fits the limits; otherwise what is wrong, in one line:
// "in mode whole-cycle, over its calibration range the hip reaches 75.20 deg, 15.20 deg above its maximum
// ...".
std::string leg_range_refusal(const Model& model, MapperMode mode, const JointRange& hip_limits,
                              const JointRange& knee_limits);

}  // namespace rehab
