#include "udp_drive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rehab/components/udp_datagram.hpp"

namespace rehab::components {

UdpDrive::UdpDrive(JointLimitSet limits, JointVector initial_deg, std::uint32_t stream_id, Send send)
    : limits_(limits), stream_id_(stream_id), send_(std::move(send)) {
  check_limits(limits_, initial_deg);
  if (!send_) throw std::invalid_argument("UdpDrive: no send function");
  for (std::size_t j = 0; j < kActuatedJoints; ++j) command_[j].position_deg = initial_deg[j];
  reference_ = initial_deg;
}

void UdpDrive::track(const JointVector& reference) {
  reference_ = reference;
  holding_ = false;
}

void UdpDrive::hold() {
  for (std::size_t j = 0; j < kActuatedJoints; ++j) reference_[j] = command_[j].position_deg;
  holding_ = true;
}

void UdpDrive::send_hold(int datagrams, double dt_s) {
  hold();
  for (int k = 0; k < datagrams; ++k) step(dt_s);
}

void UdpDrive::step(double dt_s) {
  if (!(dt_s > 0.0)) return;
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    JointStateSim& q = command_[j];
    const JointLimits& l = limits_[j];
    const double max_step = l.max_velocity_deg_s * dt_s;
    const double wanted = reference_[j] - q.position_deg;
    // Land exactly on the reference when it is within reach: the drive gets the very value the guard passed.
    double next =
        std::abs(wanted) <= max_step ? reference_[j] : q.position_deg + std::copysign(max_step, wanted);
    if (next < l.min_deg || next > l.max_deg) {  // only a guard that passes out-of-limit references gets here
      next = std::clamp(next, l.min_deg, l.max_deg);
      ++limit_hits_;
    }
    q.velocity_deg_s = (next - q.position_deg) / dt_s;
    q.position_deg = next;
  }
  time_ns_ += std::llround(dt_s * 1e9);
  udp::DriveDatagram d;
  d.stream_id = stream_id_;
  d.seq = seq_++;
  d.time_ns = time_ns_;
  d.flags = static_cast<std::uint16_t>((holding_ ? udp::kHoldFlag : 0) | (stopped() ? udp::kStopFlag : 0));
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
