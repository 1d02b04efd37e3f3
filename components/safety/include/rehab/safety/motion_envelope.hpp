// The motion envelope as a pure limiter: every command the actuator bridge gives a backend is one step of
// this class, so no setpoint sequence, however crafted, can make the commanded joint leave the envelope
// (position, velocity, acceleration, jerk of joint_limits.hpp). A jump becomes limited motion, never a step.
//
//   rehab::safety::MotionEnvelope envelope(limits, 0.01);     // 100 Hz control period
//   envelope.reset(measured_posture);                         // at rest where the joint is
//   const auto& cmd = envelope.track({20.0, 30.0});            // one period toward the setpoint
//   backend.command(cmd);                                     // position, velocity, acceleration
//   envelope.brake();                                         // one period of the fastest stop
//
// Discrete model per joint, h the control period, x the acceleration chosen for the period:
//   a' = x,  v' = v + x h,  p' = p + v' h
// so the limits hold exactly for the finite differences of the commanded positions:
//   |x - a| <= J h (jerk),  |x| <= A,  |v'| <= V,  min <= p' <= max.
// Each period the choice x is taken only if, from the state it leads to, the braking law (brake_choice)
// reaches standstill without breaking any limit (checked by running it: at most a few dozen periods). The
// braking law's own choice from a state that passed that check leads to a state that passes it (its
// braking run is the tail of the one checked), so once the envelope starts at rest inside the limits every
// later state can still stop inside them: this is the invariant the unit tests try to break.
// Tracking: where the joint is on the setpoint track (it reached the previous setpoint), the step lands
// exactly on the new setpoint if that is within the limits, so a setpoint stream the joint can follow
// passes unchanged; otherwise the joint moves toward the setpoint as fast as the limits allow without
// passing it (its braking run must stop short of it) and lands on it when it can.
// Setpoints are clamped to the soft limits first. Non-finite setpoints are the caller's to refuse: they are
// treated as "brake" here, never followed.
#pragma once

#include <cstdint>

#include "rehab/safety/joint_limits.hpp"

namespace rehab::safety {

struct JointMotion {
  double position_deg = 0.0;
  double velocity_deg_s = 0.0;
  double acceleration_deg_s2 = 0.0;
};
using MotionState = std::array<JointMotion, kJoints>;

// What bound the last step, per joint (a bit set of these).
enum LimitFlag : std::uint8_t {
  kSoftPosition = 1,  // the setpoint lay outside the soft limits and was clamped
  kDynamics = 2,      // the step could not land on the setpoint: velocity, acceleration or jerk bound it
};

class MotionEnvelope;

// The only way to an actuator backend: a command the envelope made. Nothing else can construct one, so a
// backend cannot be handed a position the limiter did not produce.
class LimitedCommand final {
 public:
  const MotionState& motion() const { return motion_; }

 private:
  friend class MotionEnvelope;
  explicit LimitedCommand(const MotionState& motion) : motion_(motion) {}
  MotionState motion_;
};

class MotionEnvelope final {
 public:
  // Throws InputError (check_joint_limits) for bad limits, or for a control period that is not > 0.
  MotionEnvelope(const JointLimitSet& limits, double period_s);

  // At rest at `position_deg` (a measured posture). False, and nothing changed, when a position is not
  // finite or lies outside the hard limits: such a joint cannot be commanded (a drive fault).
  [[nodiscard]] bool reset(const JointVector& position_deg);

  // One control period toward `setpoint_deg`; returns the new commanded state.
  const MotionState& track(const JointVector& setpoint_deg);
  // One control period of the braking law: decelerates to standstill within the limits, then stays.
  const MotionState& brake();

  const MotionState& state() const { return state_; }
  // The current commanded state, as the backends take it.
  LimitedCommand command() const { return LimitedCommand(state_); }
  // Limit flags of the last step, per joint.
  const std::array<std::uint8_t, kJoints>& limited() const { return limited_; }
  bool at_rest() const;
  const JointLimitSet& limits() const { return limits_; }
  double period_s() const { return h_; }

 private:
  JointLimitSet limits_;
  double h_;
  MotionState state_{};
  JointVector last_setpoint_{};
  bool have_setpoint_ = false;
  std::array<std::uint8_t, kJoints> limited_{};
};

// The pieces of the limiter, exposed for the unit tests (pure functions of their inputs).
namespace envelope_detail {
struct Interval {
  double lo, hi;
};
// Accelerations allowed for the next period by the jerk, acceleration and velocity limits alone.
Interval dynamic_bounds(const JointMotion& s, const JointLimits& l, double h);
JointMotion advance(const JointMotion& s, double acceleration, double h);
// The braking law's acceleration for the next period: toward v = 0 and a = 0 as fast as the jerk and
// acceleration limits allow.
double brake_choice(const JointMotion& s, const JointLimits& l, double h);
// True when the braking law from `s` reaches standstill keeping every limit, its positions within
// [lo_deg, hi_deg] (the hard limits; tracking narrows them to stop short of a setpoint).
bool can_stop_within(const JointMotion& s, const JointLimits& l, double h, double lo_deg, double hi_deg);
// Periods the braking law may take at most before it is deemed not to stop.
int max_braking_periods(const JointLimits& l, double h);
}  // namespace envelope_detail

}  // namespace rehab::safety
