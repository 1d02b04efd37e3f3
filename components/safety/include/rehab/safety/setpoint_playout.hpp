// A jitter buffer for the leg setpoints: the actuator bridge plays them by their own stamps, a fixed delay
// behind the stream and interpolated to its control instants, instead of taking at each control tick the
// setpoint that arrived last. Pure: no clock, no I/O, no allocation (a fixed ring).
//
// Why: a zero-order hold on a free-running tick turns arrival jitter into steps. Setpoints that arrive
// within a fraction of a millisecond of the tick give ticks with none and ticks with two; the target then
// holds for a period and steps twice, the motion envelope limits the double step, and on a walk this
// repeated until the repeated-clamping stop latched (docs/SAFETY.md, "Setpoints played by their stamps").
// At a control rate above the setpoint rate the hold steps at every setpoint.
//
//   rehab::safety::SetpointPlayout playout(PlayoutConfig{0.02});
//   playout.push(arrival_s, stamp_s, {20.0, 30.0});   // each valid setpoint: steady-clock arrival, its stamp
//   if (const auto target = playout.at(now_s)) supervisor.follow(*target);   // each control period
//   playout.reset();                                   // an empty setpoint, end of stream, (re)activation
//
// The timeline: the stamps are the sender's clock (the arm sample's time), the arrivals the bridge's steady
// clock; both are taken to run at the same rate. The fastest transit is the smallest (arrival - stamp)
// over the recent setpoints (offset_window_s, at most kCapacity of them), since jitter only ever adds.
// The offset played follows it as a first-order lag (offset_time_constant_s), updated at every at(): a
// change of the fastest transit becomes a playing rate off by a few parts in ten thousand, never a jump of
// the played time, which at a fast control rate would be a jump of velocity. A setpoint with stamp s is due
// at s + offset + delay_s, and at(now) interpolates between the setpoints around the stamp time
// now - offset - delay_s, which never goes back. Before the oldest it gives the oldest. Past the newest
// (the stream is later than the delay allows) it holds the newest and counts an underflow. A stamp that does
// not increase starts a new timeline with that setpoint (counted): a stream without usable stamps is played
// as a zero-order hold, as without the buffer.
//
// Two interpolations. Linear passes through every setpoint: at a control rate equal to the setpoint rate
// the joint gets exactly the setpoints, each one period later. At a faster control rate its velocity steps
// at every setpoint, which the envelope's acceleration and jerk limits cannot pass; there the uniform cubic
// B-spline of the setpoints (kCubic) is the one: continuous to the acceleration, its velocity, acceleration
// and jerk are weighted means of the setpoints' own first, second and third differences, so a setpoint
// stream inside the envelope at its own rate stays inside it at any control rate. It rounds each setpoint
// by a sixth of its second difference (0.17 deg at 10,000 deg/s^2 and 100 Hz) and needs one setpoint more
// ahead: a delay of two setpoint periods plus the jitter allowed.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "rehab/safety/joint_limits.hpp"

namespace rehab::safety {

enum class PlayoutInterpolation : std::uint8_t { kLinear, kCubic };

struct PlayoutConfig {
  double delay_s = 0.02;         // behind the fastest transit: one setpoint period (two for kCubic) + jitter
  double offset_window_s = 1.0;  // how far back the fastest transit is looked for
  double offset_time_constant_s = 2.0;  // how fast the offset played follows the fastest transit
  PlayoutInterpolation interpolation = PlayoutInterpolation::kLinear;
};

// Throws InputError naming the parameter for a delay or window that is not finite, a delay < 0 or a
// window <= 0.
void check_playout_config(const PlayoutConfig& config);

struct PlayoutCounts {
  std::uint64_t pushed = 0;
  std::uint64_t underflows = 0;  // control periods past what the setpoints cover: the newest held (linear),
                                 // or the last segment with its end repeated (cubic)
  std::uint64_t late = 0;        // setpoints that arrived after their stamp time had been played
  std::uint64_t restarts = 0;    // stamps that did not increase: a new timeline from that setpoint
  std::uint64_t dropped = 0;     // setpoints pushed out of the full ring before they were played
};

class SetpointPlayout final {
 public:
  static constexpr std::size_t kCapacity = 128;

  // Throws as check_playout_config.
  explicit SetpointPlayout(PlayoutConfig config);

  // A valid setpoint (finite positions: the caller classifies), arrived at `arrival_s` (steady clock), its
  // stamp `stamp_s` (the sender's seconds).
  void push(double arrival_s, double stamp_s, const JointVector& position);
  // The target at `now_s` (steady clock), or nothing before the first push after a reset.
  std::optional<JointVector> at(double now_s);
  // Forgets the setpoints and the timeline (the next push starts a new one); the counts stay.
  void reset();

  bool empty() const { return size_ == 0; }
  const PlayoutCounts& counts() const { return counts_; }
  // The smallest arrival - stamp in the window (s), the offset the last at() played with (s), and how far
  // behind the newest stamp the last target was played (s).
  double fastest_transit_s() const { return fastest_transit_s_; }
  double offset_s() const { return offset_s_; }
  double last_lag_s() const { return last_lag_s_; }
  const PlayoutConfig& config() const { return config_; }

 private:
  struct Entry {
    double arrival_s;
    double stamp_s;
    JointVector position;
  };
  const Entry& entry(std::size_t i) const { return ring_[(first_ + i) % kCapacity]; }
  // Entry i clamped to the ones held: the cubic's end points repeated.
  const JointVector& position(long i) const;
  JointVector cubic(std::size_t segment, double u) const;
  void update_fastest_transit(double arrival_s);

  PlayoutConfig config_;
  std::array<Entry, kCapacity> ring_{};
  std::size_t first_ = 0, size_ = 0;
  double fastest_transit_s_ = 0.0, offset_s_ = 0.0;
  double last_at_s_ = 0.0;
  bool played_ = false;
  double play_stamp_s_ = 0.0;  // the stamp time of the last target: never goes back
  double last_lag_s_ = 0.0;
  PlayoutCounts counts_;
};

}  // namespace rehab::safety
