// rehab-actuator-bridge: drives the exoskeleton's hip and knee from rt/rehab/leg/setpoints, inside the motion
// envelope and under the safety state machine (docs/SAFETY.md). Every control period:
//   SafetySupervisor::decide   track the setpoint (soft start first) or brake (hold, stop, ramp-out)
//   MotionEnvelope::track/brake the limited command: position, velocity, acceleration, jerk
//   ActuatorBackend::command   the simulated joints (actuator_sim.hpp) or a UDP drive (udp_drive.hpp)
// The setpoints are played by their own stamps, control.setpoint_delay_s behind the stream and interpolated
// to the control instants (setpoint_playout.hpp), so that arrival jitter never turns into steps; the
// deadline and every stop still count from their arrival.
// It publishes rt/rehab/actuator/joint_states (measured position and velocity, rad and rad/s) and
// rt/rehab/actuator/safety (state, latched cause, the envelope's command), at control.rate_hz while active
// and at once on every stop, E-stop or re-arm.
//
//   rehab-actuator-bridge --param backend=udp --param udp.drive_address=192.168.1.20
//   rehab estop --domain 7            # latched on this side; rehab rearm releases it
//
// A normal end of the session (an end_of_stream message on the setpoints, messages.hpp: the replay's end, a
// deactivated mapper or sensor bridge, the UDP source's END datagram) brakes to a hold with no stop: the
// silence after it is no fault, and the next setpoint is a soft start.
// A protective stop (setpoint deadline, DDS deadline or liveliness of the setpoint stream, E-stop, a
// malformed setpoint, repeated clamping, a drive fault) brakes to standstill within the envelope and stays
// latched through anything upstream, lifecycle transitions included, until a re-arm command that its cause
// no longer holds against; the motion then restarts with a soft start from where the joint stands.
#include "actuator_bridge_component.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "actuator_sim.hpp"
#include "cia402_drive.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/components/udp_socket.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/trial.hpp"
#include "rehab/safety/interaction_monitors.hpp"
#include "rehab/safety/safety_supervisor.hpp"
#include "rehab/safety/setpoint_playout.hpp"
#include "rehab_msgs/msg/ActuatorSafetyPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "udp_drive.hpp"

namespace rehab::components {
namespace {

using JointStateReader = Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using JointStateWriter = Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using SafetyWriter = Writer<rehab_msgs::msg::ActuatorSafety, rehab_msgs::msg::ActuatorSafetyPubSubType>;
using safety::SafetyState;
using safety::SetpointKind;
namespace Cmd = rehab_msgs::msg::LifecycleCommand_Constants;

double steady_seconds(Clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

safety::SupervisorConfig read_supervisor_config(Params& p) {
  safety::SupervisorConfig c;
  c.setpoint_deadline_s = p.get_double("protective_stop.setpoint_deadline_s", 0.03, 1e-3, 10.0);
  c.max_limited_in_row = static_cast<int>(p.get_int("protective_stop.max_limited_in_row", 50, 1, 1000000));
  c.ramp_in_s = p.get_double("soft_start.ramp_in_s", 2.0, 0.01, 60.0);
  return c;
}

// Half a turn: the largest magnitude of a setpoint angle on the wire that can be a joint angle at all.
constexpr double kMaxPlausibleRadians = 3.141592653589793;

// A setpoint message as the supervisor takes it: valid, empty (hold) or malformed, with what is wrong.
struct ClassifiedSetpoint {
  SetpointKind kind = SetpointKind::kMalformed;
  JointVector position{};
  std::string problem;
};

ClassifiedSetpoint classify(const sensor_msgs::msg::JointState& m, const std::vector<std::string>& names) {
  ClassifiedSetpoint c;
  const std::string at = "setpoint " + m.header().frame_id() + ": ";
  if (is_end_of_stream(m)) {  // the session ended normally: hold, and the silence after it is no fault
    c.kind = SetpointKind::kEndOfStream;
    return c;
  }
  if (m.name() != names) {
    c.problem = at + "joint names are not [" + names[0] + ", " + names[1] + "]";
    return c;
  }
  if (m.position().empty()) {
    c.kind = SetpointKind::kEmpty;
    return c;
  }
  if (m.position().size() != kActuatedJoints) {
    c.problem = at + std::to_string(m.position().size()) + " positions, expected 0 or 2";
    return c;
  }
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    if (!std::isfinite(m.position()[j])) {
      c.problem = at + safety::kJointNames[j] + " position is not finite";
      return c;
    }
    // Radians on the wire. No hip or knee angle is beyond half a turn: a value that is was sent in degrees
    // (a rehab-rig 0.1 mapper) or is garbage, and clamping it to the soft limits would drive the joint there
    // at full speed until the repeated-clamping stop; it is a bad setpoint at once instead.
    if (std::abs(m.position()[j]) > kMaxPlausibleRadians) {
      c.problem = at + safety::kJointNames[j] + " position " + std::to_string(m.position()[j]) +
                  " rad is beyond +/-pi: not a joint angle in radians (a sender in degrees?)";
      return c;
    }
    c.position[j] = wire_to_deg(m.position()[j]);  // the envelope works in degrees
  }
  c.kind = SetpointKind::kValid;
  return c;
}

class ActuatorBridge final : public Component {
 public:
  ActuatorBridge(Node& node, Params& p) : node_(node), supervisor_(read_supervisor_config(p)) {
    const std::string side = p.get_string("side", "right-arm-left-leg");
    const auto parsed = parse_side(side);
    require(parsed.has_value(),
            "parameter 'side': '" + side + "' is not right-arm-left-leg or left-arm-right-leg");
    const std::string leg = *parsed == Side::kRightArmLeftLeg ? "left_" : "right_";
    names_ = {leg + "hip_flexion", leg + "knee_flexion"};
    rate_hz_ = p.get_double("control.rate_hz", 100.0, 1.0, 10000.0);
    safety::PlayoutConfig playout;
    playout.delay_s = p.get_double("control.setpoint_delay_s", 0.02, 0.0, 1.0);
    const std::string interpolation = p.get_string("control.setpoint_interpolation", "linear");
    require(interpolation == "linear" || interpolation == "cubic",
            "parameter control.setpoint_interpolation: '" + interpolation + "' is not linear or cubic");
    if (interpolation == "cubic") playout.interpolation = safety::PlayoutInterpolation::kCubic;
    if (playout.delay_s > 0.0) playout_.emplace(playout);
    limits_file_ = p.get_string("limits_file", "");
    if (limits_file_.empty()) limits_file_ = config_path("joint_limits.yaml");
    limits_ = safety::load_joint_limits(limits_file_);
    // The stops a resisting leg needs (docs/SAFETY.md): their bounds from the same file.
    safety::ResistingLegSwitches switches;
    switches.following_error = p.get_bool("protective_stop.following_error", true);
    switches.interaction_torque = p.get_bool("protective_stop.interaction_torque", false);
    resisting_leg_.emplace(safety::load_interaction_limits(limits_file_), switches);
    dynamics_.natural_frequency_hz = p.get_double("sim.natural_frequency_hz", 4.0, 1e-3, 1000.0);
    dynamics_.damping_ratio = p.get_double("sim.damping_ratio", 1.0, 0.0, 100.0);
    substeps_ = static_cast<int>(p.get_int("sim.substeps", 10, 1, 1000));
    dynamics_.hip_inertia_kg_m2 = p.get_double("sim.inertia.hip_kg_m2", 1.5, 1e-3, 100.0);
    dynamics_.knee_inertia_kg_m2 = p.get_double("sim.inertia.knee_kg_m2", 0.4, 1e-3, 100.0);
    backend_name_ = p.get_string("backend", "sim");
    require(backend_name_ == "sim" || backend_name_ == "udp" || backend_name_ == "cia402",
            "parameter 'backend': '" + backend_name_ + "' is not sim, udp or cia402");
    const JointVector sim_initial = {p.get_double("sim.initial.hip_deg", 0.0, -360.0, 360.0),
                                     p.get_double("sim.initial.knee_deg", 0.0, -360.0, 360.0)};
    const JointVector udp_initial = {p.get_double("udp.initial.hip_deg", 0.0, -360.0, 360.0),
                                     p.get_double("udp.initial.knee_deg", 0.0, -360.0, 360.0)};
    initial_ = backend_name_ == "udp" ? udp_initial : sim_initial;
    const std::string initial = backend_name_ == "udp" ? "udp.initial." : "sim.initial.";
    for (std::size_t j = 0; j < kActuatedJoints; ++j)
      require(limits_[j].within(initial_[j]), "parameter " + initial + safety::kJointNames[j] +
                                                  "_deg is outside the joint limits of " + limits_file_);
    drive_address_ = p.get_string("udp.drive_address", "127.0.0.1");
    drive_port_ = static_cast<std::uint16_t>(p.get_int("udp.drive_port", 7312, 1, 65535));
    feedback_address_ = p.get_string("udp.feedback_address", "127.0.0.1");
    feedback_port_ = static_cast<std::uint16_t>(p.get_int("udp.feedback_port", 7313, 0, 65535));
    feedback_timeout_s_ = p.get_double("udp.feedback_timeout_s", 0.05, 1e-3, 10.0);
    feedback_wait_s_ = p.get_double("udp.feedback_wait_s", 1.0, 0.0, 60.0);
    read_cia402_params(p);
    // Up for the node's whole life, not only while configured: an E-stop is confirmed in every state.
    safety_writer_ = std::make_unique<SafetyWriter>(node_.participant(), topics::kActuatorSafety);
  }

  void on_configure() override {
    std::unique_ptr<ActuatorBackend> backend;
    std::unique_ptr<UdpSocket> socket, feedback_socket;
    UdpDrive* drive = nullptr;
    if (backend_name_ == "cia402") {
      // The bus only: the drives are started on activation (cia402_activate) and released on deactivation.
      can_bus_ = std::make_unique<CanBus>(can_interface_, can_trace_);
    } else if (backend_name_ == "udp") {
      try {
        socket = std::make_unique<UdpSocket>(UdpSocket::sender(drive_address_, drive_port_));
      } catch (const InputError& e) {
        throw InputError(std::string("parameters udp.drive_address, udp.drive_port: ") + e.what());
      }
      // A new stream id per run, so that the drive sees a restarted bridge as such (docs/UDP.md).
      const auto stream_id = static_cast<std::uint32_t>(
          static_cast<std::uint64_t>(getpid()) * 2654435761u ^
          static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()));
      UdpSocket* out = socket.get();
      // The drive's measured state comes back on its own port (udp.feedback_port 0: none, the state is the
      // command).
      std::optional<UdpDrive::Feedback> feedback;
      if (feedback_port_ != 0) {
        try {
          feedback_socket =
              std::make_unique<UdpSocket>(UdpSocket::bind(feedback_address_, feedback_port_, 0.01));
        } catch (const InputError& e) {
          throw InputError(std::string("parameters udp.feedback_address, udp.feedback_port: ") + e.what());
        }
        UdpSocket* in = feedback_socket.get();
        // Drive states are taken from the drive's own address only (udp.drive_address).
        feedback = UdpDrive::Feedback{
            [in](std::uint8_t* b, std::size_t n, std::uint32_t& from) { return in->receive_now(b, n, from); },
            feedback_timeout_s_, [] { return steady_seconds(Clock::now()); },
            UdpSocket::ipv4(drive_address_, "parameter udp.drive_address")};
      }
      auto d = std::make_unique<UdpDrive>(
          limits_, initial_, stream_id, [out](const std::vector<std::uint8_t>& b) { return out->send(b); },
          std::move(feedback));
      drive = d.get();
      backend = std::move(d);
    } else {
      backend = std::make_unique<ActuatorSim>(limits_, dynamics_, substeps_, initial_);
    }
    auto envelope = std::make_unique<safety::MotionEnvelope>(limits_, 1.0 / rate_hz_);
    auto state = std::make_unique<JointStateWriter>(node_.participant(), topics::kActuatorJointStates);
    ReaderStatusHandlers status;
    status.deadline_missed = [this](int total) {
      node_.post([this, total] {
        supervisor_.on_dds_deadline_missed(steady_seconds(Clock::now()),
                                           "DDS deadline of " + topics::kLegSetpoints.name + " missed (" +
                                               std::to_string(total) + " in all)");
        after_event();
      });
    };
    status.liveliness_changed = [this](int alive, int not_alive) {
      node_.post([this, alive, not_alive] {
        // Alive again only when no writer is lost: one lost writer is a lost stream.
        supervisor_.on_liveliness(not_alive == 0 || alive > 0,
                                  "setpoint writer liveliness lost (" + std::to_string(not_alive) + " lost)");
        after_event();
      });
    };
    auto setpoints = std::make_unique<JointStateReader>(
        node_.participant(), topics::kLegSetpoints,
        [this](sensor_msgs::msg::JointState&& m) {
          node_.run_or_post([this, m = std::move(m)] { on_setpoint(m); });
        },
        std::move(status));
    socket_ = std::move(socket);
    feedback_socket_ = std::move(feedback_socket);
    drive_ = drive;
    backend_ = std::move(backend);
    envelope_ = std::move(envelope);
    if (drive_)
      std::cerr << "rehab-actuator-bridge: UDP drive backend, commands to " << socket_->describe() << " at "
                << rate_hz_ << " Hz, "
                << (feedback_socket_
                        ? "drive states on " + feedback_socket_->describe()
                        : std::string("no drive feedback (udp.feedback_port 0): the state is the command"))
                << "\n";
    state_ = std::move(state);
    setpoints_ = std::move(setpoints);
  }

  void on_activate() override {
    if (can_bus_) cia402_activate();
    // A UDP drive's posture is its latest drive state: one taken now, not one from before.
    if (drive_ && !drive_->await_feedback(feedback_wait_s_))
      throw std::runtime_error(
          "no drive state from the drive on " + feedback_socket_->describe() + " within " +
          std::to_string(std::lround(feedback_wait_s_ * 1e3)) +
          " ms (udp.feedback_wait_s): is it running and sending to this port? Not activated: "
          "the soft start needs the measured posture");
    // The soft start begins where the joints are measured, at rest: never a reset of the joint state.
    const JointVector posture = positions(backend_->state());
    if (!envelope_->reset(posture)) {
      if (cia402_) cia402_release();
      throw std::runtime_error("the measured posture (hip " + std::to_string(posture[0]) + ", knee " +
                               std::to_string(posture[1]) + " deg) is outside the joint limits of " +
                               limits_file_ + ": the joints cannot be commanded");
    }
    supervisor_.activate(steady_seconds(Clock::now()));
    if (playout_) playout_->reset();
    resisting_leg_->reset();
    next_step_ = Clock::now();
    periods_ = 0;
    // The drives' SYNC on its own absolute-deadline clock, half a period after each control step: the
    // step's RPDOs are ready before it even when the step wakes late by up to half a period (docs/DRIVES.md).
    if (cia402_) {
      // The first SYNC a period after the enable climb's last one (the drives' period unbroken), the
      // control step half a period before it.
      const Clock::time_point first_sync =
          std::max(cia402_->last_step_sync() + control_period(), next_step_ + control_period() / 2);
      next_step_ = first_sync - control_period() / 2;
      cia402_->start_sync_thread(first_sync, 1.0 / rate_hz_, cia402_sync_priority_);
      std::cerr << "rehab-actuator-bridge: CiA 402 SYNC thread at " << rate_hz_
                << " Hz, half a period after the control step: " << cia402_->sync_thread_report() << "\n";
    }
    after_event();
  }

  void on_deactivate() override {
    // Ramp-out: brake to standstill within the envelope, period by period, before the node goes inactive.
    supervisor_.deactivate();
    const auto period = control_period();
    auto next = Clock::now();
    const int max_periods = 10 * safety::envelope_detail::max_braking_periods(limits_[0], 1.0 / rate_hz_) +
                            10 * safety::envelope_detail::max_braking_periods(limits_[1], 1.0 / rate_hz_);
    for (int k = 0; k < max_periods && supervisor_.state() == SafetyState::kRampingOut; ++k) {
      control_step(Clock::now());
      next += period;
      std::this_thread::sleep_until(next);
    }
    // The drive is told to hold before the datagrams stop, more than once against a lost datagram.
    if (drive_) drive_->send_hold(kDeactivationHoldDatagrams, 1.0 / rate_hz_, supervisor_.latched());
    if (cia402_) cia402_release();
    after_event();
  }

  void on_cleanup() override {
    if (cia402_) cia402_release();
    // The simulated leg stays where it is: a configure after this one starts the joints at this posture,
    // not back at sim.initial (a real joint does not jump home either).
    if (backend_ && !drive_) initial_ = positions(backend_->state());
    setpoints_.reset();
    state_.reset();
    envelope_.reset();
    drive_ = nullptr;
    backend_.reset();
    socket_.reset();
    feedback_socket_.reset();
    can_bus_.reset();
  }

  bool on_command(std::uint8_t command) override {
    if (command == Cmd::ESTOP) {
      ++estop_commands_;
      supervisor_.estop("an E-stop command");
      std::cerr << "rehab-actuator-bridge: E-STOP latched\n";
      after_event();
      return true;
    }
    if (command == Cmd::REARM) {
      ++rearm_commands_;
      // A drive in Fault is reset (controlword bit 7 edge) only on a re-arm; this one is refused while the
      // drive is still in Fault, the next one is taken once the drive is out of it and the cause gone.
      if (cia402_) cia402_->request_fault_reset();
      if (!cia402_ && can_bus_) cia402_reset_pending_ = true;  // inactive: taken on the next activation
      last_rearm_ = supervisor_.rearm(steady_seconds(Clock::now()));
      if (last_rearm_.accepted) resisting_leg_->reset();  // the command restarts from the posture
      std::cerr << "rehab-actuator-bridge: re-arm " << (last_rearm_.accepted ? "accepted: " : "refused: ")
                << last_rearm_.reason << "\n";
      after_event();
      return true;
    }
    return false;
  }

  Clock::time_point on_tick(Clock::time_point now) override {
    const auto period = control_period();
    while (next_step_ <= now) {
      control_step(now);
      next_step_ += period;
      if (now - next_step_ > std::chrono::seconds(1)) {  // far behind (suspended): skip, do not race
        next_step_ = now + period;
        ++overruns_;
      }
    }
    return next_step_;
  }

  void diagnose(Diagnosis& d) override {
    d.add("safety_state", std::string(to_string(supervisor_.state())));
    d.add("stop_cause", std::string(to_string(supervisor_.cause())));
    d.add("estop_latched", std::string(supervisor_.estop_latched() ? "true" : "false"));
    d.add("protective_stops", supervisor_.stops());
    d.add("estop_commands", estop_commands_);
    d.add("rearm_commands", rearm_commands_);
    d.add("setpoints", received_);
    d.add("setpoints_empty", empty_);
    d.add("ends_of_stream", ends_);
    d.add("ends_of_stream_held", supervisor_.ends_of_stream());
    d.add("setpoints_malformed", malformed_);
    d.add("setpoints_clamped", clamped_);
    d.add("setpoints_limited", limited_);
    d.add("control_overruns", overruns_);
    if (playout_) {
      const safety::PlayoutCounts& c = playout_->counts();
      d.add("setpoint_delay_s", std::to_string(playout_->config().delay_s));
      d.add("setpoint_interpolation",
            std::string(playout_->config().interpolation == safety::PlayoutInterpolation::kCubic ? "cubic"
                                                                                                 : "linear"));
      d.add("setpoint_lag_s", std::to_string(playout_->last_lag_s()));
      d.add("setpoint_underflows", c.underflows);
      d.add("setpoints_late", c.late);
      d.add("setpoint_timeline_restarts", c.restarts);
      d.add("setpoints_dropped", c.dropped);
    } else {
      d.add("setpoint_delay_s", std::string("0 (the latest setpoint, held)"));
    }
    d.add("backend", backend_name_);
    d.add("limits_file", limits_file_);
    if (drive_) {
      d.add("drive_destination", socket_->describe());
      d.add("drive_datagrams_sent", drive_->datagrams_sent());
      d.add("drive_send_failures", drive_->send_failures());
      if (drive_->send_failures() > 0) d.raise(1, "datagrams to the drive failed (nothing listening?)");
      if (drive_->has_feedback()) {
        const UdpDriveFeedbackCounters& f = drive_->feedback_counters();
        d.add("drive_feedback_from", feedback_socket_->describe());
        d.add("drive_states", f.received);
        d.add("drive_states_stale", f.stale);
        d.add("drive_states_other_sender", f.other_sender);
        d.add("drive_states_other_bridge", f.other_bridge);
        if (f.other_sender > 0) d.raise(1, "datagrams on the drive feedback port not from udp.drive_address");
        std::uint64_t malformed = 0;
        for (std::size_t e = 1; e < f.refused.size(); ++e) {
          if (f.refused[e] == 0) continue;
          malformed += f.refused[e];
          d.add("drive_states_malformed_" + std::string(udp::to_string(static_cast<udp::DecodeError>(e))),
                f.refused[e]);
        }
        if (malformed > 0) d.raise(1, "malformed datagrams on the drive feedback port");
        d.add("drive_command_lag", drive_->command_lag());
        if (const auto& s = drive_->last_drive_state()) {
          d.add("drive_holding", std::string(s->flags & udp::kHoldingFlag ? "true" : "false"));
          d.add("drive_watchdog", std::string(s->flags & udp::kWatchdogFlag ? "true" : "false"));
        }
        if (!drive_->fault().empty()) d.raise(2, "drive: " + drive_->fault());
      } else {
        d.add("drive_feedback_from", std::string("none"));
        d.raise(1, "no drive feedback (udp.feedback_port 0): the published joint state is the command");
      }
    }
    if (can_bus_) d.add("can_interface", can_interface_);
    if (cia402_) {
      for (std::size_t j = 0; j < kActuatedJoints; ++j) {
        const std::string joint = safety::kJointNames[j];
        d.add(joint + "_drive_state", std::string(cia402::to_string(cia402_->io(j).state)));
        d.add(joint + "_drive_tpdos", static_cast<std::uint64_t>(cia402_->io(j).tpdos));
      }
      d.add("can_syncs_sent", static_cast<std::uint64_t>(cia402_->syncs_sent()));
      d.add("can_sync_thread", cia402_->sync_thread_report());
      d.add("can_sync_stale_periods", cia402_->stale_sync_periods());
      d.add("can_sync_withheld_periods", cia402_->withheld_sync_periods());
      d.add("can_sync_overruns", cia402_->sync_overruns());
      if (!cia402_->fault().empty()) d.raise(2, "drive: " + cia402_->fault());
    }
    if (backend_) {
      d.add("hip_deg", std::to_string(backend_->state()[0].position_deg));
      d.add("knee_deg", std::to_string(backend_->state()[1].position_deg));
      d.add("limit_hits", backend_->limit_hits());
      if (backend_->limit_hits() > 0) d.raise(2, "a joint hit a hard position limit");
    }
    if (supervisor_.latched())
      d.raise(2, "protective stop (" + std::string(to_string(supervisor_.cause())) +
                     "): " + supervisor_.detail());
    if (clamped_ > 0) d.raise(1, "setpoints clamped to the soft position limits");
    if (limited_ > 0) d.raise(1, "setpoints limited by the envelope (steps, overspeed)");
    if (malformed_ > 0) d.raise(1, "malformed setpoints (names, sizes, non-finite)");
    // The readers each stream's writer has matched: a session starts the bridge only once the recorder is
    // among them, so its first state and safety messages are sent to the recorder, not left to the writer's
    // history (docs/RELIABILITY.md "The recorder loses nothing").
    d.add("safety_subscribers", std::to_string(safety_writer_->matched()));
    d.add("state_subscribers", std::to_string(state_ ? state_->matched() : 0));
    const std::uint64_t failures = (state_ ? state_->failures() : 0) + safety_writer_->failures();
    d.add("write_failures", failures);
    if (failures > 0) d.raise(2, "writes failed");
  }

 private:
  Clock::duration control_period() const {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz_));
  }

  void on_setpoint(const sensor_msgs::msg::JointState& m) {
    if (!node_.active() || !backend_) return;
    ++received_;
    const ClassifiedSetpoint c = classify(m, names_);
    if (c.kind == SetpointKind::kEmpty) ++empty_;
    if (c.kind == SetpointKind::kEndOfStream) {
      ++ends_;
      std::cerr << "rehab-actuator-bridge: the setpoint stream ended normally (end_of_stream): "
                << (supervisor_.latched() ? "the latched stop stays" : "braking to a hold, no stop") << "\n";
    }
    if (c.kind == SetpointKind::kMalformed && malformed_++ == 0)
      std::cerr << "rehab-actuator-bridge: " << c.problem << "\n";
    const double arrival_s = steady_seconds(Clock::now());
    if (playout_) {
      // Only a stream being followed is played; a hold, an end or a bad setpoint starts a new timeline.
      if (c.kind == SetpointKind::kValid)
        playout_->push(arrival_s, to_seconds(m.header().stamp()), c.position);
      else
        playout_->reset();
    }
    supervisor_.on_setpoint(arrival_s, c.kind, c.position, c.problem);
    after_event();
  }

  // The stops a resisting leg needs (docs/SAFETY.md): the command against the measured joints.
  void check_resisting_leg(double now_s) {
    const JointStates& q = backend_->state();
    JointVector commanded{};
    for (std::size_t j = 0; j < kActuatedJoints; ++j) commanded[j] = envelope_->state()[j].position_deg;
    resisting_leg_->check(supervisor_, now_s, commanded, positions(q), {q[0].torque_nm, q[1].torque_nm},
                          backend_->measures_torque());
  }

  // backend cia402: the drive file beside joint_limits.yaml, checked whole (InputError naming the file and
  // field: exit 2), and 0x60C2 must be the control period.
  void read_cia402_params(Params& p) {
    can_interface_ = p.get_string("can.interface", "cannelloni:20000:127.0.0.1:20001");
    can_trace_ = p.get_string("can.trace", "");
    drives_file_ = p.get_string("cia402.drives_file", "");
    cia402_options_.boot_timeout_s = p.get_double("cia402.boot_timeout_s", 2.0, 0.01, 60.0);
    cia402_options_.sdo_timeout_s = p.get_double("cia402.sdo_timeout_s", 0.5, 0.001, 10.0);
    cia402_options_.master_heartbeat_period_s = p.get_double("cia402.master_heartbeat_s", 0.05, 0.001, 10.0);
    cia402_options_.master_heartbeat_timeout_ms =
        static_cast<std::uint16_t>(p.get_int("cia402.drive_consumer_ms", 150, 0, 65535));
    cia402_options_.drive_heartbeat_ms =
        static_cast<std::uint16_t>(p.get_int("cia402.drive_heartbeat_ms", 10, 1, 65535));
    cia402_options_.drive_heartbeat_timeout_s =
        p.get_double("cia402.drive_heartbeat_timeout_s", 0.03, 0.001, 10.0);
    cia402_enable_timeout_s_ = p.get_double("cia402.enable_timeout_s", 1.0, 0.01, 60.0);
    cia402_sync_priority_ = static_cast<int>(p.get_int("cia402.sync_priority", 40, 0, 99));
    cia402_options_.tpdo_timeout_periods =
        static_cast<int>(p.get_int("cia402.tpdo_timeout_periods", 0, 0, 1000));
    if (backend_name_ != "cia402") return;
    if (drives_file_.empty()) {
      const std::size_t slash = limits_file_.find_last_of('/');
      drives_file_ =
          (slash == std::string::npos ? std::string() : limits_file_.substr(0, slash + 1)) + "drives.yaml";
    }
    drives_ = cia402::load_drive_config(drives_file_);
    check_cia402_drive_options(cia402_options_);
    require(std::abs(drives_.interpolation_period_ms * 1e-3 - 1.0 / rate_hz_) < 1e-9,
            drives_file_ + ": drives.interpolation_period_ms (" +
                std::to_string(drives_.interpolation_period_ms) +
                ") is not the control period of control.rate_hz (" + std::to_string(1e3 / rate_hz_) + " ms)");
  }

  // A new backend per activation: boot-up, identity, SDO configuration, PDOs, NMT start, the drives enabled.
  void cia402_activate() {
    auto d = std::make_unique<Cia402Drive>(limits_, drives_, can_bus_->get(), cia402_options_);
    d->start();
    if (cia402_reset_pending_) d->request_fault_reset();
    cia402_reset_pending_ = false;
    if (!d->await_enabled(cia402_enable_timeout_s_, 1.0 / rate_hz_)) {
      const std::string why = d->fault();
      d->release(3, 1.0 / rate_hz_);
      throw std::runtime_error("the CiA 402 drives did not reach Operation enabled within " +
                               std::to_string(cia402_enable_timeout_s_) + " s (cia402.enable_timeout_s)" +
                               (why.empty() ? std::string() : ": " + why));
    }
    cia402_ = d.get();
    backend_ = std::move(d);
  }

  void cia402_release() {
    cia402_->release(3, 1.0 / rate_hz_);
    cia402_ = nullptr;
    backend_.reset();
  }

  // A drive fault from the backend to the supervisor (latched there), when it changed.
  void take_drive_fault() {
    const std::string fault = backend_->fault();
    if (fault != drive_fault_) {
      drive_fault_ = fault;
      supervisor_.on_drive_fault(!fault.empty(), fault);
    }
  }

  // One control period: decide, limit, command, publish.
  void control_step(Clock::time_point now) {
    // CiA 402: the drives' frames before the decision, so that a drive found silent or in Fault now is
    // stopped in this period's RPDOs, not the next one's.
    if (cia402_) {
      cia402_->refresh();
      take_drive_fault();
    }
    if (playout_)
      if (const auto target = playout_->at(steady_seconds(now))) supervisor_.follow(*target);
    const safety::Decision d = supervisor_.decide(steady_seconds(now), envelope_->state());
    if (d.motion == safety::Decision::Motion::kTrack) envelope_->track(d.target);
    if (d.motion == safety::Decision::Motion::kBrake) envelope_->brake();
    if (d.motion == safety::Decision::Motion::kTrack && supervisor_.state() == SafetyState::kTracking)
      for (std::uint8_t f : envelope_->limited()) {
        if (f & safety::kSoftPosition) ++clamped_;
        if (f & safety::kDynamics) ++limited_;
      }
    supervisor_.after_step(*envelope_);
    const SafetyState s = supervisor_.state();
    const bool following = s == SafetyState::kRampingIn || s == SafetyState::kTracking;
    if (cia402_) cia402_->set_safety(s);  // the CiA 402 power state machine follows the safety state
    backend_->command(envelope_->command(), DriveFlags{!following, supervisor_.latched()});
    backend_->step(1.0 / rate_hz_);
    take_drive_fault();
    check_resisting_leg(steady_seconds(now));
    ++periods_;
    publish_state();
    after_event(true);
  }

  // Publishes the safety state each control period (`periodic`) and at once whenever it changed, then on
  // diagnostics too.
  void after_event(bool periodic = false) {
    const auto seen = std::make_tuple(supervisor_.transitions(), supervisor_.stops(), estop_commands_,
                                      rearm_commands_, supervisor_.cause());
    const bool changed = seen != last_seen_;
    if (changed || periodic) publish_safety();
    if (!changed) return;
    if (supervisor_.state() != last_state_ || supervisor_.cause() != std::get<4>(last_seen_))
      std::cerr << "rehab-actuator-bridge: safety " << to_string(last_state_) << " -> "
                << to_string(supervisor_.state())
                << (supervisor_.latched() ? " (stop: " + std::string(to_string(supervisor_.cause())) + ": " +
                                                supervisor_.detail() + ")"
                                          : "")
                << "\n";
    last_seen_ = seen;
    last_state_ = supervisor_.state();
    node_.publish_status_now();
  }

  void publish_state() {
    sensor_msgs::msg::JointState msg;
    stamp_now(msg.header());
    msg.header().frame_id(seq_frame_id(state_seq_++));
    msg.name(names_);
    msg.position(
        {deg_to_wire(backend_->state()[0].position_deg), deg_to_wire(backend_->state()[1].position_deg)});
    msg.velocity(
        {deg_to_wire(backend_->state()[0].velocity_deg_s), deg_to_wire(backend_->state()[1].velocity_deg_s)});
    (void)state_->write(msg);  // failures counted by the writer, raised on diagnostics
  }

  void publish_safety() {
    rehab_msgs::msg::ActuatorSafety msg;
    stamp_now(msg.header());
    msg.header().frame_id(seq_frame_id(safety_seq_++));
    msg.node(node_.name());
    msg.hardware_id(hostname());
    msg.period(periods_);
    msg.state(static_cast<std::uint8_t>(supervisor_.state()));
    msg.cause(static_cast<std::uint8_t>(supervisor_.cause()));
    msg.state_name(std::string(to_string(supervisor_.state())));
    msg.cause_name(std::string(to_string(supervisor_.cause())));
    msg.detail(supervisor_.detail());
    msg.estop_latched(supervisor_.estop_latched());
    msg.stops(supervisor_.stops());
    msg.estop_commands(estop_commands_);
    msg.rearm_commands(rearm_commands_);
    msg.last_rearm_accepted(last_rearm_.accepted);
    msg.last_rearm_reason(last_rearm_.reason);
    msg.deadline_stop_latency_s(supervisor_.last_deadline_stop_latency_s());
    if (envelope_) {
      for (const safety::JointMotion& q : envelope_->state()) {
        msg.command_position().push_back(deg_to_wire(q.position_deg));
        msg.command_velocity().push_back(deg_to_wire(q.velocity_deg_s));
        msg.command_acceleration().push_back(deg_to_wire(q.acceleration_deg_s2));
      }
      for (std::uint8_t f : envelope_->limited()) msg.limited().push_back(f);
    }
    (void)safety_writer_->write(msg);  // failures counted by the writer, raised on diagnostics
  }

  static void stamp_now(std_msgs::msg::Header& h) {
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    const auto stamp = to_stamp(std::chrono::duration<double>(wall).count());
    if (stamp) h.stamp(*stamp);
  }

  static const std::string& hostname() {
    static const std::string name = [] {
      char buf[256] = {};
      return gethostname(buf, sizeof(buf) - 1) == 0 ? std::string(buf) : std::string("unknown");
    }();
    return name;
  }

  Node& node_;
  safety::SafetySupervisor supervisor_;
  std::vector<std::string> names_;
  double rate_hz_ = 100.0;
  std::string limits_file_;
  safety::JointLimitSet limits_{};
  JointDynamics dynamics_;
  int substeps_ = 10;
  std::optional<safety::ResistingLegStops> resisting_leg_;
  JointVector initial_{};

  std::string backend_name_ = "sim";
  std::string drive_address_;
  std::uint16_t drive_port_ = 7312;
  std::string feedback_address_;
  std::uint16_t feedback_port_ = 7313;
  double feedback_timeout_s_ = 0.05, feedback_wait_s_ = 1.0;

  std::unique_ptr<UdpSocket> socket_;
  std::unique_ptr<UdpSocket> feedback_socket_;  // the drive's states, when udp.feedback_port is not 0
  UdpDrive* drive_ = nullptr;                   // the backend, when it is the UDP drive (its own counters)
  std::unique_ptr<ActuatorBackend> backend_;    // the backend: ActuatorSim or UdpDrive
  std::unique_ptr<safety::MotionEnvelope> envelope_;
  std::optional<safety::SetpointPlayout> playout_;  // control.setpoint_delay_s > 0
  std::unique_ptr<SafetyWriter> safety_writer_;
  std::unique_ptr<JointStateWriter> state_;
  std::unique_ptr<JointStateReader> setpoints_;
  // backend cia402 (docs/DRIVES.md): the CAN bus while configured, the drives' backend while active.
  std::string can_interface_, can_trace_, drives_file_;
  cia402::DriveSet drives_{};
  Cia402DriveOptions cia402_options_;
  double cia402_enable_timeout_s_ = 1.0;
  int cia402_sync_priority_ = 40;  // the SYNC thread's SCHED_FIFO priority (0: normal scheduling)
  std::unique_ptr<CanBus> can_bus_;
  Cia402Drive* cia402_ = nullptr;
  bool cia402_reset_pending_ = false;  // a re-arm while inactive: the drives' fault reset on activation
  Clock::time_point next_step_;
  std::string drive_fault_;
  safety::RearmOutcome last_rearm_;
  SafetyState last_state_ = SafetyState::kInactive;
  std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, std::uint64_t, safety::StopCause> last_seen_{};
  std::uint64_t state_seq_ = 0, safety_seq_ = 0, received_ = 0, empty_ = 0, ends_ = 0, malformed_ = 0,
                clamped_ = 0, limited_ = 0, overruns_ = 0, estop_commands_ = 0, rearm_commands_ = 0,
                periods_ = 0;
};

}  // namespace
}  // namespace rehab::components

namespace rehab::components {

ComponentEntry actuator_bridge_component() {
  NodeSpec spec{"actuator_bridge",
                "rehab-actuator-bridge: leg setpoints in, exoskeleton joints (simulated, or a UDP "
                "drive) out, inside the "
                "motion envelope",
                {}};
  return {std::move(spec), [](Node& node, Params& params) -> std::unique_ptr<Component> {
            return std::make_unique<ActuatorBridge>(node, params);
          }};
}

}  // namespace rehab::components
