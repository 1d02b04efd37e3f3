// The hand-over blend: where the played leg curve changes (the next restored cycle, the resume after a hold,
// a model swap), the output goes from the previous curve continued to the new curve over `tau` seconds,
// with a weight whose slope is zero at both ends, so the output's value and slope stay continuous:
//   out(t) = new(t) + (old_continued(t) - new(t)) * w((t - t0) / tau)
//
//   double hip = rehab::hand_over_blend(new_hip, old_hip, t, t0, tau);  // = old_hip at t0, = new_hip after
//   double carried = rehab::carried_on(last_value, last_slope, t_last, t);  // a value and slope carried on
#pragma once

namespace rehab {

// 1 for u <= 0, 0 for u >= 1, and between them 1 - (6u^5 - 15u^4 + 10u^3): its first and second derivatives
// are zero at both ends, so the blend adds no step in slope nor in acceleration.
double hand_over_weight(double u);

// new_value + (old_value - new_value) * hand_over_weight((t - t0) / tau); new_value when tau <= 0.
double hand_over_blend(double new_value, double old_value, double t, double t0, double tau);

// The line through (t_from, value) with `slope`, at t: a curve's value and slope carried on past its end.
inline double carried_on(double value, double slope, double t_from, double t) {
  return value + slope * (t - t_from);
}

}  // namespace rehab
