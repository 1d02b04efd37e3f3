// The simulated exoskeleton backend of rehab-actuator-bridge: each joint a second-order system tracking its
// position reference, within position and velocity limits. Pure: no clock, no I/O; the bridge steps it.
//
// Dynamics per joint (docs/COMPONENTS.md), x position (deg), v velocity (deg/s), r reference (deg):
//   a = w^2 (r - x) - 2 z w v,      w = 2 pi natural_frequency_hz, z = damping_ratio
// integrated by semi-implicit Euler with `substeps` steps per control period dt:
//   v <- clamp(v + a h, -v_max, v_max);   x <- x + v h;   h = dt / substeps
//   if x leaves [min, max]: x is clamped to the limit and v set to 0 (a hard stop).
// The reference is itself clamped to [min, max] (counted: the reference asked for more than the joint
// allows).
//
// Seam for a safety envelope / protective stop (phase 2+): every reference goes through a SetpointGuard
// before it reaches the joints (ActuatorBackend, actuator_backend.hpp); the guard may pass it, clamp it, or
// stop (the joints then hold, latched, until reset_stop()).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "actuator_backend.hpp"

namespace rehab::components {

struct JointDynamics {
  double natural_frequency_hz = 4.0;
  double damping_ratio = 1.0;
};

class ActuatorSim final : public ActuatorBackend {
 public:
  // Throws std::invalid_argument for non-finite or inconsistent limits/dynamics (min >= max, v_max <= 0,
  // ...).
  ActuatorSim(std::array<JointLimits, kActuatedJoints> limits, JointDynamics dynamics, int substeps,
              JointVector initial_deg);

  // Hold: the reference becomes the current position (the joints decelerate and stay).
  void hold() override;
  void step(double dt_s) override;

  const JointStates& state() const override { return state_; }
  const JointVector& reference() const override { return reference_; }
  std::uint64_t limit_hits() const override { return limit_hits_; }

 private:
  void track(const JointVector& reference) override { reference_ = reference; }

  std::array<JointLimits, kActuatedJoints> limits_;
  JointDynamics dynamics_;
  int substeps_;
  std::array<JointStateSim, kActuatedJoints> state_{};
  JointVector reference_{};
  std::uint64_t limit_hits_ = 0;
};

}  // namespace rehab::components
