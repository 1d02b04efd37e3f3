#include "rehab/core/hand_over.hpp"

namespace rehab {

double hand_over_weight(double u) {
  if (!(u > 0.0)) return 1.0;
  if (u >= 1.0) return 0.0;
  return 1.0 - u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

double hand_over_blend(double new_value, double old_value, double t, double t0, double tau) {
  if (!(tau > 0.0)) return new_value;
  return new_value + (old_value - new_value) * hand_over_weight((t - t0) / tau);
}

}  // namespace rehab
