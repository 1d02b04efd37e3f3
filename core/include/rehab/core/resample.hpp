// Resampling of a trial onto a uniform grid (the method runs at 100 Hz; BVH is often 30 Hz, CMU AMC 120 Hz).
//
//   rehab::Trial t100 = rehab::resample(t30, 100.0);
//
// Cubic Hermite (Catmull-Rom) interpolation, which keeps peaks far better than linear interpolation at 30 Hz.
// A new sample whose interpolation stencil touches a NaN input sample is NaN: gaps stay gaps.
// Event times are kept as they are. The new grid starts at 0 and never extrapolates past the last sample.
#pragma once

#include "rehab/core/trial.hpp"

namespace rehab {

Trial resample(const Trial& trial, double rate_hz);

}  // namespace rehab
