// The actuator's safety state machine, pure: no clock, no I/O (the bridge passes steady-clock seconds in).
// It decides, each control period, whether the motion envelope tracks a setpoint or brakes, and it latches
// protective stops that only an explicit re-arm releases (docs/SAFETY.md has the diagram and hazard table).
//
//   rehab::safety::SafetySupervisor sup(config);
//   sup.activate(now);                                  // inactive -> holding (stopped if a stop is latched)
//   sup.on_setpoint(now, SetpointKind::kValid, {20, 30});
//   Decision d = sup.decide(now, envelope.state());     // kTrack toward d.target, or kBrake
//   sup.after_step(envelope);                           // counts limited steps, notices standstill
//   sup.estop("operator");                              // latched; sup.rearm(now) releases it
//
// States:
//   inactive     lifecycle inactive: no command
//   holding      active, nothing to follow (no setpoint yet, or an empty one): brake to standstill, stay.
//                The setpoint deadline is armed by the first valid setpoint after activation or a re-arm,
//                and stays armed from then on (an empty setpoint still has to come in time), until the
//                stream says it ended normally (end of stream: the session's end, not a fault): then it
//                holds with the deadline disarmed, as after activation, and a silence stops nothing
//   ramping_in   soft start: the target blends from the posture where it began to the live setpoint over
//                ramp_in_s (smoothstep), through the envelope
//   tracking     the envelope follows the live setpoint
//   stopping     a protective stop is latched: brake within the envelope to standstill
//   stopped      latched, at standstill; only rearm() leaves it (to holding, then a soft start)
//   ramping_out  deactivation or shutdown: brake to standstill, then inactive
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "rehab/safety/motion_envelope.hpp"

namespace rehab::safety {

enum class SafetyState : std::uint8_t {
  kInactive = 0,
  kHolding = 1,
  kRampingIn = 2,
  kTracking = 3,
  kStopping = 4,
  kStopped = 5,
  kRampingOut = 6,
};

enum class StopCause : std::uint8_t {
  kNone = 0,
  kSetpointDeadline = 1,  // no setpoint message for setpoint_deadline_s (steady clock)
  kDdsDeadline = 2,       // the DDS deadline of the setpoint stream was missed
  kLivelinessLost = 3,    // the setpoint writer lost its DDS liveliness
  kEStop = 4,             // the E-stop command
  kBadSetpoint = 5,       // a non-finite or malformed setpoint
  kRepeatedClamping = 6,  // max_limited_in_row setpoints in a row the envelope had to change
  kDriveFault = 7,        // the backend reports a fault
  kFollowingError =
      8,  // measured against commanded beyond a window for longer than a time (interaction_monitors.hpp)
  kInteractionTorque =
      9,  // |measured joint torque| beyond the limits file's bound (interaction_monitors.hpp)
};

std::string_view to_string(SafetyState state);
std::string_view to_string(StopCause cause);

struct SupervisorConfig {
  double setpoint_deadline_s = 0.03;  // 3 periods at 100 Hz
  double ramp_in_s = 2.0;
  int max_limited_in_row = 50;  // setpoints the envelope had to change, in a row, while tracking
};

// Throws InputError naming the parameter for a deadline or ramp time that is not > 0 or a count < 1.
void check_supervisor_config(const SupervisorConfig& config);

enum class SetpointKind : std::uint8_t {
  kValid,        // finite positions for every joint
  kEmpty,        // "no setpoint" (the mapper has none): hold
  kMalformed,    // wrong names or sizes, non-finite values
  kEndOfStream,  // the stream ended normally (replay end, operator stop, source closed): hold, disarmed
};

struct Decision {
  enum class Motion : std::uint8_t { kNone, kTrack, kBrake } motion = Motion::kNone;
  JointVector target{};
};

struct RearmOutcome {
  bool accepted = false;
  std::string reason;  // why it was refused, or what it did
};

class SafetySupervisor final {
 public:
  explicit SafetySupervisor(SupervisorConfig config);

  void activate(double now_s);
  void deactivate();  // -> ramping_out (inactive once at standstill, in after_step)

  void on_setpoint(double now_s, SetpointKind kind, const JointVector& setpoint,
                   const std::string& detail = "");
  // The target to move toward now, from the setpoint playout (setpoint_playout.hpp): it replaces the latest
  // valid setpoint while ramping in or tracking, and changes nothing else (the deadline and the states are
  // the arrivals', on_setpoint). Ignored in every other state, and for a non-finite target.
  void follow(const JointVector& target);
  // DDS status of the setpoint stream: a missed deadline latches a stop; liveliness lost latches one and
  // persists until it is regained.
  void on_dds_deadline_missed(double now_s, const std::string& detail);
  void on_liveliness(bool alive, const std::string& detail);
  void on_drive_fault(bool faulted, const std::string& detail);
  void estop(const std::string& who);
  // A measurement monitor tripped (kFollowingError, kInteractionTorque: interaction_monitors.hpp): latched
  // like every other cause, unless inactive (nothing is commanded then).
  void on_monitor_stop(StopCause cause, const std::string& detail);
  RearmOutcome rearm(double now_s);

  // What to do this control period; also where the setpoint deadline is noticed.
  Decision decide(double now_s, const MotionState& command);
  // After the envelope stepped: limited setpoints in a row while tracking; standstill while braking.
  void after_step(const MotionEnvelope& envelope);

  SafetyState state() const { return state_; }
  StopCause cause() const { return cause_; }
  const std::string& detail() const { return detail_; }
  bool estop_latched() const { return estop_latched_; }
  bool latched() const { return cause_ != StopCause::kNone; }
  std::uint64_t stops() const { return stops_; }
  // Ends of stream that took effect (the joint was following or holding a live stream, nothing latched).
  std::uint64_t ends_of_stream() const { return ends_of_stream_; }
  std::uint64_t transitions() const { return transitions_; }
  // Seconds from the moment the setpoint deadline expired (last message + setpoint_deadline_s) to the stop,
  // for the last stop the setpoint stream caused (steady-clock or DDS deadline).
  double last_deadline_stop_latency_s() const { return deadline_latency_s_; }
  const SupervisorConfig& config() const { return config_; }

 private:
  void latch(StopCause cause, const std::string& detail);
  void stream_lost(double now_s, StopCause cause, const std::string& detail);
  void enter(SafetyState s);
  bool moving_state() const;

  SupervisorConfig config_;
  SafetyState state_ = SafetyState::kInactive;
  StopCause cause_ = StopCause::kNone;
  std::string detail_;
  bool estop_latched_ = false;
  bool liveliness_lost_ = false, drive_faulted_ = false;
  bool deadline_armed_ = false;
  bool have_setpoint_message_ = false;
  double last_message_s_ = 0.0;
  JointVector setpoint_{};
  bool ramp_origin_set_ = false;
  JointVector ramp_origin_{};
  double ramp_start_s_ = 0.0;
  int limited_in_row_ = 0;
  std::uint64_t stops_ = 0, transitions_ = 0, ends_of_stream_ = 0;
  double deadline_latency_s_ = 0.0;
};

}  // namespace rehab::safety
