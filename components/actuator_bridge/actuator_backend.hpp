// The seam between rehab-actuator-bridge and whatever moves the joints: the simulated exoskeleton
// (actuator_sim.hpp) or a real drive over UDP (udp_drive.hpp); later hardware backends derive from it too.
//
//   std::unique_ptr<ActuatorBackend> b = std::make_unique<ActuatorSim>(limits, dynamics, 10, initial);
//   LimitGuard guard(limits);
//   b->set_reference({20.0, 30.0}, guard);   // reviewed by the guard; kStop latches a protective stop
//   b->step(0.01);                           // one control tick
//   b->hold();                               // setpoint timeout / empty setpoint: stay where you are
//
// What every backend shares lives here, once: every reference goes through a SetpointGuard before it
// reaches the joints (the guard may pass it, clamp it, or stop), and a stop is latched (the joints hold,
// references are ignored) until reset_stop(). A backend only says how to track, hold and step.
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

struct JointStateSim {
  double position_deg = 0.0;
  double velocity_deg_s = 0.0;
};

inline constexpr std::size_t kActuatedJoints = 2;  // hip, knee
using JointVector = std::array<double, kActuatedJoints>;
using JointLimitSet = std::array<JointLimits, kActuatedJoints>;
using JointStates = std::array<JointStateSim, kActuatedJoints>;

enum class GuardVerdict : std::uint8_t { kPass, kClamped, kStop };

// Reviews a reference before it is applied. The default guard (LimitGuard) clamps to the position limits.
class SetpointGuard {
 public:
  virtual ~SetpointGuard() = default;
  virtual GuardVerdict review(JointVector& reference, const JointStates& state) = 0;
};

class LimitGuard final : public SetpointGuard {
 public:
  explicit LimitGuard(JointLimitSet limits) : limits_(limits) {}
  GuardVerdict review(JointVector& reference, const JointStates& state) override;

 private:
  JointLimitSet limits_;
};

// Throws std::invalid_argument naming the joint for non-finite or inconsistent limits (min >= max,
// v_max <= 0) or an initial position outside them.
void check_limits(const JointLimitSet& limits, const JointVector& initial_deg);

class ActuatorBackend {
 public:
  virtual ~ActuatorBackend() = default;

  // A new reference, reviewed by the guard. Returns the verdict (kStop latches a protective stop).
  GuardVerdict set_reference(JointVector reference, SetpointGuard& guard);
  // Latched protective stop: hold, and ignore references until reset_stop().
  void protective_stop(const std::string& reason);
  void reset_stop();
  bool stopped() const { return stopped_; }
  const std::string& stop_reason() const { return stop_reason_; }

  // Hold: the joints stop where they are and stay until the next reference.
  virtual void hold() = 0;
  // One control tick of dt_s seconds.
  virtual void step(double dt_s) = 0;
  // Position (deg) and velocity (deg/s) per joint, as the backend knows them (docs/COMPONENTS.md).
  virtual const JointStates& state() const = 0;
  virtual const JointVector& reference() const = 0;
  // Times a joint ran into a position limit (the simulated hard stop).
  virtual std::uint64_t limit_hits() const { return 0; }

 protected:
  // The reviewed reference to follow from now on.
  virtual void track(const JointVector& reference) = 0;

 private:
  bool stopped_ = false;
  std::string stop_reason_;
};

}  // namespace rehab::components
