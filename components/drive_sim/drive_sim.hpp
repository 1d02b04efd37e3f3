// The core of rehab-drive-sim, the reference drive: what docs/UDP.md requires of a drive, on simulated
// joints. Pure: bytes and times (seconds, any epoch, never decreasing) in, a drive-state datagram out; the
// program (main.cpp) brings the socket and the clock.
//
//   DriveSimulator drive(config, now_s);
//   drive.receive(bytes, size, now_s);                       // every datagram, as it arrives
//   udp::DriveStateDatagram s = drive.tick(now_s);           // every tick: joints, watchdog, faults
//   socket.send(udp::encode(s));
//
// The joints follow each drive command (kind 2) of the current stream: the reference runs linearly from the
// previous command to this one over one command period (1 / command_rate_hz); when the next command is late
// it brakes from the command's velocity to standstill at the joint's max_acceleration (never runs on at
// speed). Each joint tracks it like the bridge's simulated joints (actuator_sim.hpp):
//   a = r'' + w^2 (r - q) + 2 z w (r' - v),   w = 2 pi natural_frequency_hz, z = damping_ratio.
// The drive holds on its own (its reference brakes to standstill at the joint's max_acceleration, then
// stays) when: it has not had a command yet; the watchdog trips (no valid command datagram for watchdog_s,
// docs/UDP.md: 3 command periods + 20 ms); or it faulted. After a hold it resumes only on a command without
// HOLD. A command with HOLD (the bridge braking or holding) is followed: it carries the bridge's braking
// trajectory. A new stream_id is a new bridge run (its seq starts anywhere); in the same stream a seq not
// ahead of the last is stale and ignored. Faults latch until the program restarts: a measured position
// beyond the hard position limits (the joint stops there), or the injected fault at fault_after_s after the
// first command.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "actuator_sim.hpp"
#include "rehab/components/udp_datagram.hpp"

namespace rehab::components {

struct DriveSimConfig {
  safety::JointLimitSet limits{};  // hard position limits (fault beyond), max_acceleration (the hold's brake)
  JointDynamics dynamics;
  JointVector initial_deg{};
  double command_rate_hz = 100.0;  // the bridge's control.rate_hz
  double watchdog_s = 0.05;        // 3 / command_rate_hz + 0.02 (watchdog_for_rate)
  std::optional<double> fault_after_s;
  std::uint32_t stream_id = 0;  // this drive run's id in its state datagrams
};

// docs/UDP.md: hold after 3 command periods plus 20 ms of scheduling margin without a valid datagram.
inline double watchdog_for_rate(double command_rate_hz) { return 3.0 / command_rate_hz + 0.02; }

struct DriveSimCounters {
  std::uint64_t applied = 0;          // valid commands of the current stream
  std::uint64_t stale = 0;            // same stream, seq not ahead: ignored
  std::uint64_t stream_restarts = 0;  // a new stream_id (the first stream included)
  std::uint64_t watchdog_holds = 0;
  std::array<std::uint64_t, udp::kDecodeErrorCount> refused{};  // by udp::DecodeError
};

class DriveSimulator final {
 public:
  // Throws InputError for bad limits, dynamics, rates, watchdog, fault time or an initial posture outside
  // the limits.
  DriveSimulator(const DriveSimConfig& config, double now_s);

  // One datagram received at now_s: refused (counted, returned), stale (counted) or applied.
  udp::DecodeError receive(const std::uint8_t* data, std::size_t size, double now_s);
  // Moves the joints to now_s, runs the watchdog and the fault checks: the drive state to send.
  udp::DriveStateDatagram tick(double now_s);

  const JointStates& state() const { return joints_; }
  bool holding() const { return hold_ || faulted(); }
  bool watchdog_tripped() const { return watchdog_tripped_; }
  bool faulted() const { return fault_ != udp::DriveFault::kNone; }
  udp::DriveFault fault() const { return fault_; }
  const DriveSimCounters& counters() const { return counters_; }
  // Seconds from the last valid command to the watchdog's hold, at its last trip (tick resolution).
  double last_watchdog_latency_s() const { return last_watchdog_latency_s_; }

 private:
  struct Reference {
    double position_deg = 0.0, velocity_deg_s = 0.0;
  };
  void integrate_to(double now_s);
  void start_hold();
  Reference reference_at(std::size_t joint, double t_s) const;

  DriveSimConfig config_;
  double period_s_;
  double now_s_;
  JointStates joints_{};
  // The command being followed: from `from_` at command_s_ to `to_` one command period later, and its
  // velocity there.
  JointVector from_{}, to_{}, to_velocity_{};
  double command_s_ = 0.0;
  bool hold_ = true;                                // the drive's own hold (no command yet, watchdog, fault)
  std::array<Reference, kActuatedJoints> brake_{};  // its reference while holding
  bool watchdog_tripped_ = false;
  std::optional<double> last_valid_s_, first_command_s_;
  bool have_stream_ = false;
  std::uint32_t command_stream_ = 0;
  std::uint64_t command_seq_ = 0;
  std::uint16_t command_flags_ = udp::kHoldFlag;
  udp::DriveFault fault_ = udp::DriveFault::kNone;
  std::uint64_t seq_ = 0;
  double start_s_;
  DriveSimCounters counters_;
  double last_watchdog_latency_s_ = 0.0;
};

}  // namespace rehab::components
