#include "udp_drive.hpp"

#include <cmath>
#include <stdexcept>

#include "rehab/components/udp_datagram.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {

UdpDrive::UdpDrive(const safety::JointLimitSet& limits, JointVector posture_deg, std::uint32_t stream_id,
                   Send send)
    : stream_id_(stream_id), send_(std::move(send)) {
  safety::check_joint_limits(limits, "UDP drive");
  if (!send_) throw std::invalid_argument("UdpDrive: no send function");
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    require(std::isfinite(posture_deg[j]) && limits[j].within(posture_deg[j]),
            std::string("parameter udp.initial.") + safety::kJointNames[j] + "_deg is outside the joint limits");
    command_[j].position_deg = posture_deg[j];
  }
}

void UdpDrive::command(const safety::LimitedCommand& command, DriveFlags flags) {
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    command_[j].position_deg = command.motion()[j].position_deg;
    command_[j].velocity_deg_s = command.motion()[j].velocity_deg_s;
  }
  flags_ = flags;
}

void UdpDrive::send_hold(int datagrams, double dt_s, bool stop) {
  for (JointReading& q : command_) q.velocity_deg_s = 0.0;
  flags_ = {true, stop};
  for (int k = 0; k < datagrams; ++k) step(dt_s);
}

void UdpDrive::step(double dt_s) {
  if (!(dt_s > 0.0)) return;
  time_ns_ += std::llround(dt_s * 1e9);
  udp::DriveDatagram d;
  d.stream_id = stream_id_;
  d.seq = seq_++;
  d.time_ns = time_ns_;
  // STOP always comes with HOLD (docs/UDP.md).
  d.flags = static_cast<std::uint16_t>((flags_.hold || flags_.stop ? udp::kHoldFlag : 0) |
                                       (flags_.stop ? udp::kStopFlag : 0));
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    d.position_deg[j] = command_[j].position_deg;
    d.velocity_deg_s[j] = command_[j].velocity_deg_s;
  }
  if (send_(udp::encode(d)))
    ++sent_;
  else
    ++send_failures_;
}

}  // namespace rehab::components
