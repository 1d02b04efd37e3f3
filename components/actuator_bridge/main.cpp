// rehab-actuator-bridge: drives the exoskeleton's hip and knee from rt/rehab/leg/setpoints. Backends
// (parameter `backend`, actuator_backend.hpp is the seam): `sim`, the simulated joints (actuator_sim.hpp:
// second-order joints within position/velocity limits), or `udp`, a real drive sent one command datagram per
// control tick (udp_drive.hpp, docs/UDP.md). Both get the same guarded, limited references. Publishes
// rt/rehab/actuator/joint_states (position and velocity, degrees) at control.rate_hz while active: the
// simulated joints, or with `udp` the commanded state.
//
//   rehab-actuator-bridge --param backend=udp --param udp.drive_address=192.168.1.20
//
// Hold: an empty setpoint (the mapper has no cycle yet), no setpoint for setpoint_timeout_s, deactivation
// or a protective stop make the joints hold where they are (the UDP drive gets the HOLD flag; on
// deactivation kDeactivationHoldDatagrams HOLD datagrams at once; the drive holds on its own when the
// datagrams stop, docs/UDP.md).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "actuator_sim.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/components/udp_socket.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/trial.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "udp_drive.hpp"

namespace rehab::components {
namespace {

using JointStateReader = Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using JointStateWriter = Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;

JointLimits read_limits(Params& p, const std::string& joint, JointLimits d) {
  JointLimits l;
  l.min_deg = p.get_double("limits." + joint + ".min_deg", d.min_deg, -360.0, 360.0);
  l.max_deg = p.get_double("limits." + joint + ".max_deg", d.max_deg, -360.0, 360.0);
  l.max_velocity_deg_s =
      p.get_double("limits." + joint + ".max_velocity_deg_s", d.max_velocity_deg_s, 1e-3, 1e4);
  require(l.min_deg < l.max_deg, "parameters limits." + joint + ": min_deg must be < max_deg");
  return l;
}

class ActuatorBridge final : public Component {
 public:
  ActuatorBridge(Node& node, Params& p) : node_(node) {
    const std::string side = p.get_string("side", "right-arm-left-leg");
    const auto parsed = parse_side(side);
    require(parsed.has_value(),
            "parameter 'side': '" + side + "' is not right-arm-left-leg or left-arm-right-leg");
    const std::string leg = *parsed == Side::kRightArmLeftLeg ? "left_" : "right_";
    names_ = {leg + "hip_flexion", leg + "knee_flexion"};
    rate_hz_ = p.get_double("control.rate_hz", 100.0, 1.0, 10000.0);
    timeout_s_ = p.get_double("setpoint_timeout_s", 0.1, 1e-3, 60.0);
    limits_ = {read_limits(p, "hip", {-30.0, 60.0, 400.0}), read_limits(p, "knee", {-5.0, 80.0, 600.0})};
    dynamics_.natural_frequency_hz = p.get_double("sim.natural_frequency_hz", 4.0, 1e-3, 1000.0);
    dynamics_.damping_ratio = p.get_double("sim.damping_ratio", 1.0, 0.0, 100.0);
    substeps_ = static_cast<int>(p.get_int("sim.substeps", 10, 1, 1000));
    backend_name_ = p.get_string("backend", "sim");
    require(backend_name_ == "sim" || backend_name_ == "udp",
            "parameter 'backend': '" + backend_name_ + "' is not sim or udp");
    const std::string initial = backend_name_ == "udp" ? "udp.initial." : "sim.initial.";
    const JointVector sim_initial = {p.get_double("sim.initial.hip_deg", 0.0, -360.0, 360.0),
                                     p.get_double("sim.initial.knee_deg", 0.0, -360.0, 360.0)};
    const JointVector udp_initial = {p.get_double("udp.initial.hip_deg", 0.0, -360.0, 360.0),
                                     p.get_double("udp.initial.knee_deg", 0.0, -360.0, 360.0)};
    initial_ = backend_name_ == "udp" ? udp_initial : sim_initial;
    for (std::size_t j = 0; j < kActuatedJoints; ++j)
      require(initial_[j] >= limits_[j].min_deg && initial_[j] <= limits_[j].max_deg,
              "parameter " + initial + std::string(j == 0 ? "hip" : "knee") + "_deg is outside its limits");
    drive_address_ = p.get_string("udp.drive_address", "127.0.0.1");
    drive_port_ = static_cast<std::uint16_t>(p.get_int("udp.drive_port", 7312, 1, 65535));
  }

  void on_configure() override {
    std::unique_ptr<ActuatorBackend> backend;
    std::unique_ptr<UdpSocket> socket;
    UdpDrive* drive = nullptr;
    if (backend_name_ == "udp") {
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
      auto d = std::make_unique<UdpDrive>(limits_, initial_, stream_id,
                                          [out](const std::vector<std::uint8_t>& b) { return out->send(b); });
      drive = d.get();
      backend = std::move(d);
    } else {
      backend = std::make_unique<ActuatorSim>(limits_, dynamics_, substeps_, initial_);
    }
    auto guard = std::make_unique<LimitGuard>(limits_);
    auto state = std::make_unique<JointStateWriter>(node_.participant(), topics::kActuatorJointStates);
    auto setpoints = std::make_unique<JointStateReader>(
        node_.participant(), topics::kLegSetpoints, [this](sensor_msgs::msg::JointState&& m) {
          node_.post([this, m = std::move(m)] { on_setpoint(m); });
        });
    socket_ = std::move(socket);
    drive_ = drive;
    backend_ = std::move(backend);
    guard_ = std::move(guard);
    if (drive_)
      std::cerr << "rehab-actuator-bridge: UDP drive backend, commands to " << socket_->describe() << " at "
                << rate_hz_ << " Hz\n";
    state_ = std::move(state);
    setpoints_ = std::move(setpoints);
  }

  void on_activate() override {
    backend_->hold();
    holding_ = true;
    last_setpoint_ = Clock::now();
    next_step_ = Clock::now();
  }

  void on_deactivate() override {
    backend_->hold();
    holding_ = true;
    // The drive is told to hold before the datagrams stop, more than once against a lost datagram.
    if (drive_) drive_->send_hold(kDeactivationHoldDatagrams, 1.0 / rate_hz_);
  }

  void on_cleanup() override {
    setpoints_.reset();
    state_.reset();
    guard_.reset();
    drive_ = nullptr;
    backend_.reset();
    socket_.reset();
  }

  Clock::time_point on_tick(Clock::time_point now) override {
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz_));
    while (next_step_ <= now) {
      if (!holding_ && now - last_setpoint_ > std::chrono::duration<double>(timeout_s_)) {
        backend_->hold();
        holding_ = true;
        ++timeouts_;
      }
      backend_->step(1.0 / rate_hz_);
      publish_state();
      next_step_ += period;
      if (now - next_step_ > std::chrono::seconds(1)) {  // far behind (suspended): skip, do not race
        next_step_ = now + period;
        ++overruns_;
      }
    }
    return next_step_;
  }

  void diagnose(Diagnosis& d) override {
    d.add("setpoints", received_);
    d.add("setpoints_empty", empty_);
    d.add("setpoints_rejected", rejected_);
    d.add("setpoints_clamped", clamped_);
    d.add("setpoint_timeouts", timeouts_);
    d.add("control_overruns", overruns_);
    d.add("holding", std::string(holding_ ? "true" : "false"));
    d.add("backend", backend_name_);
    if (drive_) {
      d.add("drive_destination", socket_->describe());
      d.add("drive_datagrams_sent", drive_->datagrams_sent());
      d.add("drive_send_failures", drive_->send_failures());
      if (drive_->send_failures() > 0) d.raise(1, "datagrams to the drive failed (nothing listening?)");
    }
    if (backend_) {
      d.add("hip_deg", std::to_string(backend_->state()[0].position_deg));
      d.add("knee_deg", std::to_string(backend_->state()[1].position_deg));
      d.add("limit_hits", backend_->limit_hits());
      if (backend_->stopped()) d.raise(2, "protective stop: " + backend_->stop_reason());
    }
    const std::uint64_t failures = state_ ? state_->failures() : 0;
    d.add("write_failures", failures);
    if (failures > 0) d.raise(2, "writes failed");
    if (rejected_ > 0) d.raise(1, "setpoints rejected (names or sizes)");
  }

 private:
  void on_setpoint(const sensor_msgs::msg::JointState& m) {
    if (!node_.active() || !backend_) return;
    ++received_;
    if (m.name() != names_ || (m.position().size() != 0 && m.position().size() != kActuatedJoints)) {
      if (rejected_++ == 0)
        std::cerr << "rehab-actuator-bridge: rejecting setpoints: expected names [" << names_[0] << ", "
                  << names_[1] << "] with 0 or 2 positions\n";
      return;
    }
    last_setpoint_ = Clock::now();
    if (m.position().empty()) {  // no setpoint yet: hold
      ++empty_;
      if (!holding_) backend_->hold();
      holding_ = true;
      return;
    }
    const GuardVerdict v = backend_->set_reference({m.position()[0], m.position()[1]}, *guard_);
    if (v == GuardVerdict::kClamped) ++clamped_;
    holding_ = v == GuardVerdict::kStop;
  }

  void publish_state() {
    sensor_msgs::msg::JointState msg;
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    const auto stamp = to_stamp(std::chrono::duration<double>(wall).count());
    if (stamp) msg.header().stamp(*stamp);
    msg.header().frame_id(seq_frame_id(seq_++));
    msg.name(names_);
    msg.position({backend_->state()[0].position_deg, backend_->state()[1].position_deg});
    msg.velocity({backend_->state()[0].velocity_deg_s, backend_->state()[1].velocity_deg_s});
    (void)state_->write(msg);  // failures counted by the writer, raised on diagnostics
  }

  Node& node_;
  std::vector<std::string> names_;
  double rate_hz_ = 100.0, timeout_s_ = 0.1;
  std::array<JointLimits, kActuatedJoints> limits_{};
  JointDynamics dynamics_;
  int substeps_ = 10;
  JointVector initial_{};

  std::string backend_name_ = "sim";
  std::string drive_address_;
  std::uint16_t drive_port_ = 7312;

  std::unique_ptr<UdpSocket> socket_;
  UdpDrive* drive_ = nullptr;                 // the backend, when it is the UDP drive (its own counters)
  std::unique_ptr<ActuatorBackend> backend_;  // the backend: ActuatorSim or UdpDrive
  std::unique_ptr<LimitGuard> guard_;
  std::unique_ptr<JointStateWriter> state_;
  std::unique_ptr<JointStateReader> setpoints_;
  bool holding_ = true;
  Clock::time_point last_setpoint_, next_step_;
  std::uint64_t seq_ = 0, received_ = 0, empty_ = 0, rejected_ = 0, clamped_ = 0, timeouts_ = 0,
                overruns_ = 0;
};

}  // namespace
}  // namespace rehab::components

int main(int argc, char** argv) {
  using namespace rehab::components;
  const NodeSpec spec{
      "actuator_bridge",
      "rehab-actuator-bridge: leg setpoints in, exoskeleton joints (simulated, or a UDP drive) out",
      {}};
  return run_component<ActuatorBridge>(argc, argv, spec);
}
