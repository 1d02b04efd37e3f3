#include "rehab/safety/setpoint_playout.hpp"

#include <algorithm>
#include <cmath>

#include "rehab/core/error.hpp"

namespace rehab::safety {

void check_playout_config(const PlayoutConfig& c) {
  require(std::isfinite(c.delay_s) && c.delay_s >= 0.0, "parameter control.setpoint_delay_s must be >= 0");
  require(std::isfinite(c.offset_window_s) && c.offset_window_s > 0.0,
          "setpoint playout: offset_window_s must be > 0");
  require(std::isfinite(c.offset_time_constant_s) && c.offset_time_constant_s > 0.0,
          "setpoint playout: offset_time_constant_s must be > 0");
}

SetpointPlayout::SetpointPlayout(PlayoutConfig config) : config_(config) { check_playout_config(config_); }

void SetpointPlayout::reset() {
  first_ = 0;
  size_ = 0;
  played_ = false;
  last_lag_s_ = 0.0;
}

void SetpointPlayout::push(double arrival_s, double stamp_s, const JointVector& position) {
  ++counts_.pushed;
  if (size_ > 0 && !(stamp_s > entry(size_ - 1).stamp_s)) {
    ++counts_.restarts;
    reset();
  }
  if (played_ && stamp_s <= play_stamp_s_) ++counts_.late;
  if (size_ == kCapacity) {
    if (!played_ || ring_[first_].stamp_s > play_stamp_s_) ++counts_.dropped;
    first_ = (first_ + 1) % kCapacity;
    --size_;
  }
  ring_[(first_ + size_) % kCapacity] = Entry{arrival_s, stamp_s, position};
  ++size_;
  update_fastest_transit(arrival_s);
}

void SetpointPlayout::update_fastest_transit(double arrival_s) {
  // The newest entry is always inside the window, so the minimum is over at least one transit.
  double offset = entry(size_ - 1).arrival_s - entry(size_ - 1).stamp_s;
  for (std::size_t i = size_ - 1; i-- > 0;) {
    const Entry& e = entry(i);
    if (e.arrival_s < arrival_s - config_.offset_window_s) break;
    offset = std::min(offset, e.arrival_s - e.stamp_s);
  }
  fastest_transit_s_ = offset;
}

const JointVector& SetpointPlayout::position(long i) const {
  const long last = static_cast<long>(size_) - 1;
  return entry(static_cast<std::size_t>(std::clamp(i, 0L, last))).position;
}

// The uniform cubic B-spline on segment [s_i, s_i+1) at u in [0, 1], control points i-1 .. i+2.
JointVector SetpointPlayout::cubic(std::size_t segment, double u) const {
  const double v = 1.0 - u;
  const double b0 = v * v * v / 6.0;
  const double b1 = (3.0 * u * u * u - 6.0 * u * u + 4.0) / 6.0;
  const double b2 = (-3.0 * u * u * u + 3.0 * u * u + 3.0 * u + 1.0) / 6.0;
  const double b3 = u * u * u / 6.0;
  const long i = static_cast<long>(segment);
  JointVector q{};
  for (std::size_t j = 0; j < kJoints; ++j)
    q[j] = b0 * position(i - 1)[j] + b1 * position(i)[j] + b2 * position(i + 1)[j] + b3 * position(i + 2)[j];
  return q;
}

std::optional<JointVector> SetpointPlayout::at(double now_s) {
  if (size_ == 0) return std::nullopt;
  if (!played_) {
    offset_s_ = fastest_transit_s_;
  } else {
    const double dt = std::max(0.0, now_s - last_at_s_);
    offset_s_ += (fastest_transit_s_ - offset_s_) * std::min(1.0, dt / config_.offset_time_constant_s);
  }
  last_at_s_ = now_s;
  const double wanted = now_s - offset_s_ - config_.delay_s;
  const double p = played_ ? std::max(play_stamp_s_, wanted) : wanted;
  played_ = true;
  play_stamp_s_ = p;
  const bool linear = config_.interpolation == PlayoutInterpolation::kLinear;
  const Entry& newest = entry(size_ - 1);
  last_lag_s_ = newest.stamp_s - p;
  if (size_ == 1 || p <= entry(0).stamp_s) return linear ? entry(0).position : cubic(0, 0.0);
  if (p >= newest.stamp_s) {
    if (p > newest.stamp_s || !linear) ++counts_.underflows;
    return linear ? newest.position : cubic(size_ - 2, 1.0);
  }
  // The segment around p, looked for from the newest end, where it almost always is.
  std::size_t i = size_ - 1;
  while (entry(i - 1).stamp_s > p) --i;
  const Entry& a = entry(i - 1);
  const Entry& b = entry(i);
  const double w = (p - a.stamp_s) / (b.stamp_s - a.stamp_s);
  if (!linear) {
    if (i + 1 >= size_) ++counts_.underflows;  // the setpoint after b has not come: b repeated
    return cubic(i - 1, w);
  }
  JointVector target{};
  for (std::size_t j = 0; j < kJoints; ++j) target[j] = a.position[j] + w * (b.position[j] - a.position[j]);
  return target;
}

}  // namespace rehab::safety
