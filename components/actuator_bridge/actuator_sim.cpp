#include "actuator_sim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rehab::components {

ActuatorSim::ActuatorSim(std::array<JointLimits, kActuatedJoints> limits, JointDynamics dynamics,
                         int substeps, JointVector initial_deg)
    : limits_(limits), dynamics_(dynamics), substeps_(substeps) {
  check_limits(limits_, initial_deg);
  for (std::size_t j = 0; j < kActuatedJoints; ++j) state_[j].position_deg = initial_deg[j];
  if (!(dynamics_.natural_frequency_hz > 0.0 && std::isfinite(dynamics_.natural_frequency_hz)) ||
      !(dynamics_.damping_ratio >= 0.0 && std::isfinite(dynamics_.damping_ratio)))
    throw std::invalid_argument("dynamics: natural frequency must be > 0 and damping ratio >= 0");
  if (substeps_ < 1) throw std::invalid_argument("substeps must be >= 1");
  reference_ = initial_deg;
}

void ActuatorSim::hold() {
  for (std::size_t j = 0; j < kActuatedJoints; ++j) reference_[j] = state_[j].position_deg;
}

void ActuatorSim::step(double dt_s) {
  if (!(dt_s > 0.0)) return;
  const double w = 2.0 * M_PI * dynamics_.natural_frequency_hz;
  const double z = dynamics_.damping_ratio;
  const double h = dt_s / substeps_;
  for (int s = 0; s < substeps_; ++s) {
    for (std::size_t j = 0; j < kActuatedJoints; ++j) {
      JointStateSim& q = state_[j];
      const JointLimits& l = limits_[j];
      const double a = w * w * (reference_[j] - q.position_deg) - 2.0 * z * w * q.velocity_deg_s;
      q.velocity_deg_s = std::clamp(q.velocity_deg_s + a * h, -l.max_velocity_deg_s, l.max_velocity_deg_s);
      q.position_deg += q.velocity_deg_s * h;
      if (q.position_deg < l.min_deg || q.position_deg > l.max_deg) {
        q.position_deg = std::clamp(q.position_deg, l.min_deg, l.max_deg);
        q.velocity_deg_s = 0.0;
        ++limit_hits_;
      }
    }
  }
}

}  // namespace rehab::components
