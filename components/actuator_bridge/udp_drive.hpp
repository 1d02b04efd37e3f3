// The UDP drive backend of rehab-actuator-bridge: every control tick one drive-command datagram
// (docs/UDP.md, kind 2) to a real drive, carrying the limited hip/knee position and velocity command and the
// HOLD / STOP flags. Pure: the datagram goes to an injected `send` (the bridge's UdpSocket, a test's vector).
//
//   UdpDrive drive(limits, {0.0, 0.0}, stream_id, [&](const auto& bytes) { return socket.send(bytes); });
//   drive.set_reference({20.0, 30.0}, guard);   // the same guard and latched stop as the simulated joints
//   drive.step(0.01);                           // sends one datagram
//
// Command per joint and tick of dt seconds, p the command (deg), r the reviewed reference:
//   p <- p + clamp(r - p, -v_max dt, v_max dt),  velocity = (change of p) / dt,  p kept in [min, max]
// i.e. the position limit (the guard's clamp) and the velocity limit (this slew) of the joint params; the
// drive never gets a step it could not follow within v_max. There is no feedback channel: state() is the
// commanded state (documented as such on rt/rehab/actuator/joint_states). Hold: the command stays where it
// is (velocity 0) and datagrams carry HOLD until the next reference; a latched stop adds STOP.
// time_ns is the bridge's control time: the sum of the control periods stepped so far.
#pragma once

#include <functional>
#include <vector>

#include "actuator_backend.hpp"

namespace rehab::components {

// HOLD datagrams sent at once on deactivation: one lost datagram must not leave the drive without the
// hold (the drive's own watchdog, docs/UDP.md, covers losing them all).
inline constexpr int kDeactivationHoldDatagrams = 3;

class UdpDrive final : public ActuatorBackend {
 public:
  using Send = std::function<bool(const std::vector<std::uint8_t>&)>;
  // Throws std::invalid_argument as check_limits does, or for an empty `send`.
  UdpDrive(JointLimitSet limits, JointVector initial_deg, std::uint32_t stream_id, Send send);

  void hold() override;
  void step(double dt_s) override;
  // Hold, and send that in `datagrams` consecutive datagrams now (each one control period of dt_s later
  // in control time): the last thing the drive hears before the datagrams stop.
  void send_hold(int datagrams, double dt_s);
  const JointStates& state() const override { return command_; }
  const JointVector& reference() const override { return reference_; }
  std::uint64_t limit_hits() const override { return limit_hits_; }

  bool holding() const { return holding_; }
  std::uint64_t datagrams_sent() const { return sent_; }
  std::uint64_t send_failures() const { return send_failures_; }

 private:
  void track(const JointVector& reference) override;

  JointLimitSet limits_;
  std::uint32_t stream_id_;
  Send send_;
  JointStates command_{};
  JointVector reference_{};
  bool holding_ = true;
  std::uint64_t seq_ = 0;
  std::int64_t time_ns_ = 0;
  std::uint64_t sent_ = 0, send_failures_ = 0, limit_hits_ = 0;
};

}  // namespace rehab::components
