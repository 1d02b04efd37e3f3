#include "actuator_backend.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rehab::components {

GuardVerdict LimitGuard::review(JointVector& reference, const JointStates&) {
  GuardVerdict v = GuardVerdict::kPass;
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    if (!std::isfinite(reference[j])) return GuardVerdict::kStop;
    const double c = std::clamp(reference[j], limits_[j].min_deg, limits_[j].max_deg);
    if (c != reference[j]) v = GuardVerdict::kClamped;
    reference[j] = c;
  }
  return v;
}

void check_limits(const JointLimitSet& limits, const JointVector& initial_deg) {
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    const JointLimits& l = limits[j];
    if (!(std::isfinite(l.min_deg) && std::isfinite(l.max_deg) && l.min_deg < l.max_deg))
      throw std::invalid_argument("joint " + std::to_string(j) +
                                  ": position limits need min < max, both finite");
    if (!(std::isfinite(l.max_velocity_deg_s) && l.max_velocity_deg_s > 0.0))
      throw std::invalid_argument("joint " + std::to_string(j) + ": velocity limit must be > 0");
    if (!(std::isfinite(initial_deg[j]) && initial_deg[j] >= l.min_deg && initial_deg[j] <= l.max_deg))
      throw std::invalid_argument("joint " + std::to_string(j) + ": initial position outside its limits");
  }
}

GuardVerdict ActuatorBackend::set_reference(JointVector reference, SetpointGuard& guard) {
  if (stopped_) return GuardVerdict::kStop;
  const GuardVerdict v = guard.review(reference, state());
  if (v == GuardVerdict::kStop) {
    protective_stop("setpoint guard");
    return v;
  }
  track(reference);
  return v;
}

void ActuatorBackend::protective_stop(const std::string& reason) {
  hold();
  stopped_ = true;
  stop_reason_ = reason;
}

void ActuatorBackend::reset_stop() {
  stopped_ = false;
  stop_reason_.clear();
  hold();
}

}  // namespace rehab::components
