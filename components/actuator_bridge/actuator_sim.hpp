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
// before it reaches the joints; the guard may pass it, clamp it, or stop (the joints then hold, latched,
// until reset_stop()).
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace rehab::components {

struct JointLimits {
  double min_deg = -180.0;
  double max_deg = 180.0;
  double max_velocity_deg_s = 360.0;
};

struct JointDynamics {
  double natural_frequency_hz = 4.0;
  double damping_ratio = 1.0;
};

struct JointStateSim {
  double position_deg = 0.0;
  double velocity_deg_s = 0.0;
};

inline constexpr std::size_t kActuatedJoints = 2;  // hip, knee
using JointVector = std::array<double, kActuatedJoints>;

enum class GuardVerdict : std::uint8_t { kPass, kClamped, kStop };

// Reviews a reference before it is applied. The default guard (LimitGuard) clamps to the position limits.
class SetpointGuard {
 public:
  virtual ~SetpointGuard() = default;
  virtual GuardVerdict review(JointVector& reference,
                              const std::array<JointStateSim, kActuatedJoints>& state) = 0;
};

class LimitGuard final : public SetpointGuard {
 public:
  explicit LimitGuard(std::array<JointLimits, kActuatedJoints> limits) : limits_(limits) {}
  GuardVerdict review(JointVector& reference,
                      const std::array<JointStateSim, kActuatedJoints>& state) override;

 private:
  std::array<JointLimits, kActuatedJoints> limits_;
};

class ActuatorSim final {
 public:
  // Throws std::invalid_argument for non-finite or inconsistent limits/dynamics (min >= max, v_max <= 0,
  // ...).
  ActuatorSim(std::array<JointLimits, kActuatedJoints> limits, JointDynamics dynamics, int substeps,
              JointVector initial_deg);

  // A new reference; reviewed by the guard. Returns the verdict (kStop latches a protective stop).
  GuardVerdict set_reference(JointVector reference, SetpointGuard& guard);
  // Hold: the reference becomes the current position (the joints decelerate and stay).
  void hold();
  // Latched protective stop: hold, and ignore references until reset_stop().
  void protective_stop(const std::string& reason);
  void reset_stop();

  void step(double dt_s);

  const std::array<JointStateSim, kActuatedJoints>& state() const { return state_; }
  const JointVector& reference() const { return reference_; }
  bool stopped() const { return stopped_; }
  const std::string& stop_reason() const { return stop_reason_; }
  std::uint64_t limit_hits() const { return limit_hits_; }

 private:
  std::array<JointLimits, kActuatedJoints> limits_;
  JointDynamics dynamics_;
  int substeps_;
  std::array<JointStateSim, kActuatedJoints> state_{};
  JointVector reference_{};
  bool stopped_ = false;
  std::string stop_reason_;
  std::uint64_t limit_hits_ = 0;
};

}  // namespace rehab::components
