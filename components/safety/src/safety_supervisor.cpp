#include "rehab/safety/safety_supervisor.hpp"

#include <algorithm>
#include <cmath>

#include "rehab/core/error.hpp"

namespace rehab::safety {

std::string_view to_string(SafetyState state) {
  switch (state) {
    case SafetyState::kInactive:
      return "inactive";
    case SafetyState::kHolding:
      return "holding";
    case SafetyState::kRampingIn:
      return "ramping_in";
    case SafetyState::kTracking:
      return "tracking";
    case SafetyState::kStopping:
      return "stopping";
    case SafetyState::kStopped:
      return "stopped";
    case SafetyState::kRampingOut:
      return "ramping_out";
  }
  return "?";
}

std::string_view to_string(StopCause cause) {
  switch (cause) {
    case StopCause::kNone:
      return "none";
    case StopCause::kSetpointDeadline:
      return "setpoint_deadline";
    case StopCause::kDdsDeadline:
      return "dds_deadline";
    case StopCause::kLivelinessLost:
      return "liveliness_lost";
    case StopCause::kEStop:
      return "estop";
    case StopCause::kBadSetpoint:
      return "bad_setpoint";
    case StopCause::kRepeatedClamping:
      return "repeated_clamping";
    case StopCause::kDriveFault:
      return "drive_fault";
    case StopCause::kFollowingError:
      return "following_error";
    case StopCause::kInteractionTorque:
      return "interaction_torque";
  }
  return "?";
}

void check_supervisor_config(const SupervisorConfig& c) {
  require(std::isfinite(c.setpoint_deadline_s) && c.setpoint_deadline_s > 0.0,
          "parameter protective_stop.setpoint_deadline_s must be > 0");
  require(std::isfinite(c.ramp_in_s) && c.ramp_in_s > 0.0, "parameter soft_start.ramp_in_s must be > 0");
  require(c.max_limited_in_row >= 1, "parameter protective_stop.max_limited_in_row must be >= 1");
}

SafetySupervisor::SafetySupervisor(SupervisorConfig config) : config_(config) {
  check_supervisor_config(config_);
}

void SafetySupervisor::enter(SafetyState s) {
  if (s == state_) return;
  state_ = s;
  ++transitions_;
  limited_in_row_ = 0;
  ramp_origin_set_ = false;
}

bool SafetySupervisor::moving_state() const {
  return state_ == SafetyState::kHolding || state_ == SafetyState::kRampingIn ||
         state_ == SafetyState::kTracking;
}

void SafetySupervisor::latch(StopCause cause, const std::string& detail) {
  if (cause == StopCause::kEStop) estop_latched_ = true;
  if (cause_ == StopCause::kNone) {  // the first cause is the one shown; rearm clears them all
    cause_ = cause;
    detail_ = detail;
    ++stops_;
  }
  if (moving_state()) enter(SafetyState::kStopping);
}

void SafetySupervisor::activate(double now_s) {
  if (state_ != SafetyState::kInactive) return;
  deadline_armed_ = false;
  have_setpoint_message_ = false;
  last_message_s_ = now_s;
  // A stop latched before (an E-stop while inactive, a stop before deactivation) survives: nothing but rearm
  // releases it.
  enter(latched() ? SafetyState::kStopping : SafetyState::kHolding);
}

void SafetySupervisor::deactivate() {
  if (state_ == SafetyState::kInactive) return;
  enter(SafetyState::kRampingOut);
}

void SafetySupervisor::on_setpoint(double now_s, SetpointKind kind, const JointVector& setpoint,
                                   const std::string& detail) {
  if (state_ == SafetyState::kInactive || state_ == SafetyState::kRampingOut) return;
  have_setpoint_message_ = true;
  last_message_s_ = now_s;
  if (!moving_state()) return;  // stopping / stopped: seen (for rearm), never followed
  // The deadline watches the stream from the first setpoint the joint follows on: before it (after
  // activation or a re-arm, while the mapper warms up) the joint stands still and a gap moves nothing.
  if (kind == SetpointKind::kValid) deadline_armed_ = true;
  switch (kind) {
    case SetpointKind::kEndOfStream:
      // A normal end: brake to standstill and hold, and the silence that follows is no fault. The deadline
      // re-arms with the next followed setpoint, whose motion is a soft start again.
      if (deadline_armed_ || state_ != SafetyState::kHolding) ++ends_of_stream_;
      deadline_armed_ = false;
      enter(SafetyState::kHolding);
      return;
    case SetpointKind::kMalformed:
      latch(StopCause::kBadSetpoint, detail.empty() ? "malformed setpoint" : detail);
      return;
    case SetpointKind::kEmpty:
      if (state_ != SafetyState::kHolding) enter(SafetyState::kHolding);
      return;
    case SetpointKind::kValid:
      setpoint_ = setpoint;
      if (state_ == SafetyState::kHolding) {
        enter(SafetyState::kRampingIn);
        ramp_start_s_ = now_s;
      }
      return;
  }
}

void SafetySupervisor::follow(const JointVector& target) {
  if (state_ != SafetyState::kRampingIn && state_ != SafetyState::kTracking) return;
  if (std::all_of(target.begin(), target.end(), [](double x) { return std::isfinite(x); }))
    setpoint_ = target;
}

void SafetySupervisor::stream_lost(double now_s, StopCause cause, const std::string& detail) {
  if (!(deadline_armed_ && moving_state())) return;
  deadline_latency_s_ = now_s - (last_message_s_ + config_.setpoint_deadline_s);
  latch(cause, detail);
}

void SafetySupervisor::on_dds_deadline_missed(double now_s, const std::string& detail) {
  stream_lost(now_s, StopCause::kDdsDeadline, detail);
}

void SafetySupervisor::on_liveliness(bool alive, const std::string& detail) {
  liveliness_lost_ = !alive;
  if (!alive && deadline_armed_ && moving_state()) latch(StopCause::kLivelinessLost, detail);
}

void SafetySupervisor::on_drive_fault(bool faulted, const std::string& detail) {
  drive_faulted_ = faulted;
  if (faulted && state_ != SafetyState::kInactive) latch(StopCause::kDriveFault, detail);
}

void SafetySupervisor::estop(const std::string& who) { latch(StopCause::kEStop, "E-stop from " + who); }

void SafetySupervisor::on_monitor_stop(StopCause cause, const std::string& detail) {
  if (state_ != SafetyState::kInactive && cause != StopCause::kNone) latch(cause, detail);
}

RearmOutcome SafetySupervisor::rearm(double now_s) {
  if (!latched()) return {true, "nothing to re-arm: no stop latched"};
  if (state_ == SafetyState::kStopping) return {false, "still stopping: re-arm once at standstill"};
  if (drive_faulted_) return {false, "the drive still reports a fault"};
  if (liveliness_lost_) return {false, "the setpoint writer's liveliness is still lost"};
  const bool stream_cause = cause_ == StopCause::kSetpointDeadline || cause_ == StopCause::kDdsDeadline;
  if (stream_cause && state_ != SafetyState::kInactive &&
      (!have_setpoint_message_ || now_s - last_message_s_ > config_.setpoint_deadline_s))
    return {false, "setpoints still missing: none within the last " +
                       std::to_string(config_.setpoint_deadline_s) + " s"};
  cause_ = StopCause::kNone;
  detail_.clear();
  estop_latched_ = false;
  // The deadline restarts with the next setpoint; the motion restarts with a soft start from where the
  // joint stands.
  deadline_armed_ = false;
  if (state_ == SafetyState::kStopped) enter(SafetyState::kHolding);
  return {true, "re-armed"};
}

Decision SafetySupervisor::decide(double now_s, const MotionState& command) {
  Decision d;
  if (deadline_armed_ && moving_state() && now_s - last_message_s_ > config_.setpoint_deadline_s)
    stream_lost(now_s, StopCause::kSetpointDeadline,
                "no setpoint for " + std::to_string(now_s - last_message_s_) + " s (deadline " +
                    std::to_string(config_.setpoint_deadline_s) + " s)");
  switch (state_) {
    case SafetyState::kInactive:
      return d;
    case SafetyState::kHolding:
    case SafetyState::kStopping:
    case SafetyState::kStopped:
    case SafetyState::kRampingOut:
      d.motion = Decision::Motion::kBrake;
      return d;
    case SafetyState::kRampingIn: {
      if (!ramp_origin_set_) {
        for (std::size_t j = 0; j < kJoints; ++j) ramp_origin_[j] = command[j].position_deg;
        ramp_origin_set_ = true;
      }
      const double u = std::clamp((now_s - ramp_start_s_) / config_.ramp_in_s, 0.0, 1.0);
      const double w = u * u * (3.0 - 2.0 * u);  // smoothstep: zero slope at both ends
      for (std::size_t j = 0; j < kJoints; ++j)
        d.target[j] = ramp_origin_[j] + w * (setpoint_[j] - ramp_origin_[j]);
      d.motion = Decision::Motion::kTrack;
      if (u >= 1.0) enter(SafetyState::kTracking);
      return d;
    }
    case SafetyState::kTracking:
      d.target = setpoint_;
      d.motion = Decision::Motion::kTrack;
      return d;
  }
  return d;
}

void SafetySupervisor::after_step(const MotionEnvelope& envelope) {
  if (state_ == SafetyState::kTracking) {
    const bool limited = std::any_of(envelope.limited().begin(), envelope.limited().end(),
                                     [](std::uint8_t f) { return f != 0; });
    limited_in_row_ = limited ? limited_in_row_ + 1 : 0;
    if (limited_in_row_ >= config_.max_limited_in_row)
      latch(
          StopCause::kRepeatedClamping,
          std::to_string(limited_in_row_) + " setpoints in a row outside the envelope (limited or clamped)");
  }
  if (!envelope.at_rest()) return;
  if (state_ == SafetyState::kStopping) enter(SafetyState::kStopped);
  if (state_ == SafetyState::kRampingOut) enter(SafetyState::kInactive);
}

}  // namespace rehab::safety
