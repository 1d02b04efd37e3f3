#include "drive_sim.hpp"

#include <algorithm>
#include <cmath>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

constexpr double kMaxSubstepS = 0.0005;  // integration step of the joints
constexpr long kMaxSubsteps = 200000;  // a long pause (a stopped process) is integrated coarser, not forever

}  // namespace

DriveSimulator::DriveSimulator(const DriveSimConfig& config, double now_s)
    : config_(config), period_s_(0.0), now_s_(now_s), start_s_(now_s) {
  safety::check_joint_limits(config_.limits, "drive simulator");
  require(config_.dynamics.natural_frequency_hz > 0.0 &&
              std::isfinite(config_.dynamics.natural_frequency_hz) && config_.dynamics.damping_ratio >= 0.0 &&
              std::isfinite(config_.dynamics.damping_ratio),
          "drive simulator: --natural-frequency-hz must be > 0 and --damping-ratio >= 0");
  require(config_.command_rate_hz > 0.0 && std::isfinite(config_.command_rate_hz),
          "drive simulator: --command-rate-hz must be > 0");
  require(config_.watchdog_s > 0.0 && std::isfinite(config_.watchdog_s),
          "drive simulator: --watchdog-s must be > 0");
  require(!config_.fault_after_s || (*config_.fault_after_s >= 0.0 && std::isfinite(*config_.fault_after_s)),
          "drive simulator: --fault-after-s must be >= 0");
  require(std::isfinite(now_s), "drive simulator: the start time is not finite");
  period_s_ = 1.0 / config_.command_rate_hz;
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    const double q = config_.initial_deg[j];
    require(std::isfinite(q) && config_.limits[j].within(q), std::string("drive simulator: --initial-") +
                                                                 safety::kJointNames[j] +
                                                                 "-deg is outside the joint limits");
    joints_[j].position_deg = from_[j] = to_[j] = q;
    brake_[j] = {q, 0.0};
  }
}

DriveSimulator::Reference DriveSimulator::reference_at(std::size_t j, double t_s) const {
  if (hold_) return brake_[j];
  const double u = (t_s - command_s_) / period_s_;
  if (u < 1.0) return {from_[j] + (to_[j] - from_[j]) * std::max(u, 0.0), (to_[j] - from_[j]) / period_s_};
  // Past the command and no next one yet: brake from the command's velocity to standstill within the
  // acceleration limit, never run on at speed (a late datagram costs at most v^2 / 2a beyond the command).
  const double v = to_velocity_[j];
  const double a = config_.limits[j].max_acceleration_deg_s2;
  const double tau = std::min(t_s - command_s_ - period_s_, std::abs(v) / a);
  return {to_[j] + v * tau - std::copysign(0.5 * a * tau * tau, v), v - std::copysign(a * tau, v)};
}

void DriveSimulator::start_hold() {
  if (hold_) return;
  for (std::size_t j = 0; j < kActuatedJoints; ++j) brake_[j] = reference_at(j, now_s_);
  hold_ = true;
}

void DriveSimulator::integrate_to(double now_s) {
  const double dt = now_s - now_s_;
  if (!(dt > 0.0)) return;
  const long n = std::min(kMaxSubsteps, static_cast<long>(std::ceil(dt / kMaxSubstepS)));
  const double h = dt / static_cast<double>(n);
  const double w = 2.0 * M_PI * config_.dynamics.natural_frequency_hz;
  const double z = config_.dynamics.damping_ratio;
  const double t0 = now_s_;
  for (long k = 1; k <= n; ++k) {
    const double t = t0 + h * static_cast<double>(k);
    for (std::size_t j = 0; j < kActuatedJoints; ++j) {
      if (hold_) {  // the hold's reference brakes to standstill within the joint's acceleration limit
        Reference& b = brake_[j];
        const double dv = config_.limits[j].max_acceleration_deg_s2 * h;
        b.velocity_deg_s =
            std::abs(b.velocity_deg_s) <= dv ? 0.0 : b.velocity_deg_s - std::copysign(dv, b.velocity_deg_s);
        b.position_deg += b.velocity_deg_s * h;
      }
      const Reference r = reference_at(j, t);
      JointReading& q = joints_[j];
      const double a =
          w * w * (r.position_deg - q.position_deg) + 2.0 * z * w * (r.velocity_deg_s - q.velocity_deg_s);
      q.velocity_deg_s += a * h;
      q.position_deg += q.velocity_deg_s * h;
      const safety::JointLimits& l = config_.limits[j];
      if (!l.within(q.position_deg)) {  // the hard stop: the joint stops there, the drive faults
        q.position_deg = std::clamp(q.position_deg, l.min_position_deg, l.max_position_deg);
        q.velocity_deg_s = 0.0;
        if (!faulted()) {
          fault_ = udp::DriveFault::kPositionLimit;
          now_s_ = t;
          start_hold();
          for (Reference& b : brake_) b.velocity_deg_s = 0.0;
          brake_[j].position_deg = q.position_deg;
        }
      }
    }
  }
  now_s_ = now_s;
}

udp::DecodeError DriveSimulator::receive(const std::uint8_t* data, std::size_t size, double now_s) {
  const udp::Decoded<udp::DriveDatagram> d = udp::decode_drive(data, size);
  if (!d) {
    ++counters_.refused[static_cast<std::size_t>(d.error)];
    return d.error;
  }
  const udp::DriveDatagram& c = d.datagram;
  if (have_stream_ && c.stream_id == command_stream_ && c.seq <= command_seq_) {
    ++counters_.stale;
    return udp::DecodeError::kNone;
  }
  if (!have_stream_ || c.stream_id != command_stream_) ++counters_.stream_restarts;
  integrate_to(now_s);
  have_stream_ = true;
  command_stream_ = c.stream_id;
  command_seq_ = c.seq;
  command_flags_ = c.flags;
  last_valid_s_ = now_s_;
  watchdog_tripped_ = false;
  ++counters_.applied;
  if (!first_command_s_) first_command_s_ = now_s_;
  if (faulted()) return udp::DecodeError::kNone;                            // latched: holds whatever comes
  if (hold_ && (c.flags & udp::kHoldFlag)) return udp::DecodeError::kNone;  // resume only without HOLD
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    from_[j] = reference_at(j, now_s_).position_deg;
    to_[j] = c.position_deg[j];
    to_velocity_[j] = c.velocity_deg_s[j];
  }
  command_s_ = now_s_;
  hold_ = false;
  return udp::DecodeError::kNone;
}

udp::DriveStateDatagram DriveSimulator::tick(double now_s) {
  integrate_to(now_s);
  if (last_valid_s_ && !watchdog_tripped_ && now_s_ - *last_valid_s_ > config_.watchdog_s) {
    watchdog_tripped_ = true;
    ++counters_.watchdog_holds;
    last_watchdog_latency_s_ = now_s_ - *last_valid_s_;
    start_hold();
  }
  if (config_.fault_after_s && first_command_s_ && !faulted() &&
      now_s_ - *first_command_s_ >= *config_.fault_after_s) {
    fault_ = udp::DriveFault::kInjected;
    start_hold();
  }
  udp::DriveStateDatagram s;
  s.stream_id = config_.stream_id;
  s.seq = seq_++;
  s.time_ns = std::llround((now_s_ - start_s_) * 1e9);
  const bool holding = hold_ || (command_flags_ & udp::kHoldFlag) != 0;
  s.flags = static_cast<std::uint16_t>(
      (holding ? udp::kHoldingFlag : 0) | (watchdog_tripped_ ? udp::kWatchdogFlag : 0) |
      (faulted() ? udp::kFaultFlag : 0) | (have_stream_ ? 0 : udp::kNoCommandFlag));
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    s.position_deg[j] = joints_[j].position_deg;
    s.velocity_deg_s[j] = joints_[j].velocity_deg_s;
  }
  if (have_stream_) {
    s.command_stream_id = command_stream_;
    s.command_seq = command_seq_;
  }
  s.fault_code = static_cast<std::uint16_t>(fault_);
  return s;
}

}  // namespace rehab::components
