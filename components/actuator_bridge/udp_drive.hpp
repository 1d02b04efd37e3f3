// The UDP drive backend of rehab-actuator-bridge: every control tick one drive-command datagram
// (docs/UDP.md, kind 2) to a real drive, carrying the envelope's hip/knee position and velocity command and
// the HOLD / STOP flags. Pure: the datagram goes to an injected `send` (the bridge's UdpSocket, a test's
// vector).
//
//   UdpDrive drive(limits, {0.0, 0.0}, stream_id, [&](const auto& bytes) { return socket.send(bytes); });
//   drive.command(envelope.command(), {.hold = false, .stop = false});
//   drive.step(0.01);                           // sends one datagram
//
// The command is the envelope's, so the drive never gets a step it could not follow within the joint
// limits. There is no feedback channel: state() is the commanded state (documented as such on
// rt/rehab/actuator/joint_states). time_ns is the bridge's control time: the sum of the control periods
// stepped so far.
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
  // Throws InputError for bad limits or a posture outside them, std::invalid_argument for an empty `send`.
  UdpDrive(const safety::JointLimitSet& limits, JointVector posture_deg, std::uint32_t stream_id, Send send);

  void command(const safety::LimitedCommand& command, DriveFlags flags) override;
  void step(double dt_s) override;
  // HOLD (and STOP when `stop`) at zero velocity in `datagrams` consecutive datagrams now, each one control
  // period of dt_s later in control time: the last thing the drive hears before the datagrams stop.
  void send_hold(int datagrams, double dt_s, bool stop);
  const JointStates& state() const override { return command_; }

  bool holding() const { return flags_.hold; }
  std::uint64_t datagrams_sent() const { return sent_; }
  std::uint64_t send_failures() const { return send_failures_; }

 private:
  std::uint32_t stream_id_;
  Send send_;
  JointStates command_{};
  DriveFlags flags_{};
  std::uint64_t seq_ = 0;
  std::int64_t time_ns_ = 0;
  std::uint64_t sent_ = 0, send_failures_ = 0;
};

}  // namespace rehab::components
