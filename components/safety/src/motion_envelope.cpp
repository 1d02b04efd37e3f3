#include "rehab/safety/motion_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rehab/core/error.hpp"

namespace rehab::safety {
namespace envelope_detail {
namespace {

// Relative slack of the limit checks: rounding in the state update must not turn a legal step into a
// "violation" (1e-9 of a limit is far below anything a drive resolves).
constexpr double kSlack = 1e-9;
// Below these the joint is at rest (deg/s, deg/s^2): rounding residue of the last braking period.
constexpr double kRestVelocity = 1e-9;
constexpr double kRestAcceleration = 1e-6;
// How far past a setpoint the braking run of a catching-up joint may reach (deg): lets it land on the
// setpoint with the small velocity of the last period instead of stopping short forever.
constexpr double kLandingTolerance = 0.01;

bool at_rest(const JointMotion& s) {
  return std::abs(s.velocity_deg_s) < kRestVelocity && std::abs(s.acceleration_deg_s2) < kRestAcceleration;
}

}  // namespace

Interval dynamic_bounds(const JointMotion& s, const JointLimits& l, double h) {
  const double jerk_step = l.max_jerk_deg_s3 * h;
  return {std::max({s.acceleration_deg_s2 - jerk_step, -l.max_acceleration_deg_s2,
                    (-l.max_velocity_deg_s - s.velocity_deg_s) / h}),
          std::min({s.acceleration_deg_s2 + jerk_step, l.max_acceleration_deg_s2,
                    (l.max_velocity_deg_s - s.velocity_deg_s) / h})};
}

JointMotion advance(const JointMotion& s, double acceleration, double h) {
  JointMotion n;
  n.acceleration_deg_s2 = acceleration;
  n.velocity_deg_s = s.velocity_deg_s + acceleration * h;
  n.position_deg = s.position_deg + n.velocity_deg_s * h;
  return n;
}

double brake_choice(const JointMotion& s, const JointLimits& l, double h) {
  const double v = s.velocity_deg_s, a = s.acceleration_deg_s2;
  const double J = l.max_jerk_deg_s3, A = l.max_acceleration_deg_s2;
  const double jerk_step = J * h;
  // Standstill in one period, with an acceleration the next period may drop to zero.
  const double stop_now = -v / h;
  if (std::abs(stop_now - a) <= jerk_step && std::abs(stop_now) <= std::min(A, jerk_step)) return stop_now;
  // Otherwise the acceleration x whose period, followed by a ramp of x back to zero at the jerk limit
  // (velocity change x|x|/2J), ends at v = 0: v + x h + x|x|/(2J) = 0, increasing in x.
  const double x = v <= 0.0 ? -jerk_step + std::sqrt(jerk_step * jerk_step - 2.0 * J * v)
                            : jerk_step - std::sqrt(jerk_step * jerk_step + 2.0 * J * v);
  return std::clamp(x, std::max(a - jerk_step, -A), std::min(a + jerk_step, A));
}

int max_braking_periods(const JointLimits& l, double h) {
  const double worst_s =
      l.max_velocity_deg_s / l.max_acceleration_deg_s2 + 3.0 * l.max_acceleration_deg_s2 / l.max_jerk_deg_s3;
  return 2 * static_cast<int>(std::ceil(worst_s / h)) + 20;
}

bool can_stop_within(const JointMotion& start, const JointLimits& l, double h, double lo_deg, double hi_deg) {
  const double jerk_step = l.max_jerk_deg_s3 * h * (1.0 + kSlack);
  const double A = l.max_acceleration_deg_s2 * (1.0 + kSlack);
  const double V = l.max_velocity_deg_s * (1.0 + kSlack);
  JointMotion s = start;
  const int periods = max_braking_periods(l, h);
  for (int k = 0;; ++k) {
    if (!(s.position_deg >= lo_deg && s.position_deg <= hi_deg) || !(std::abs(s.velocity_deg_s) <= V) ||
        !(std::abs(s.acceleration_deg_s2) <= A))
      return false;
    if (at_rest(s)) return true;
    if (k == periods) return false;
    const double x = brake_choice(s, l, h);
    if (!(std::abs(x - s.acceleration_deg_s2) <= jerk_step)) return false;
    s = advance(s, x, h);
  }
}

}  // namespace envelope_detail

using namespace envelope_detail;

MotionEnvelope::MotionEnvelope(const JointLimitSet& limits, double period_s) : limits_(limits), h_(period_s) {
  check_joint_limits(limits_, "motion envelope");
  require(std::isfinite(period_s) && period_s > 0.0, "motion envelope: control period must be > 0 s");
}

bool MotionEnvelope::reset(const JointVector& position_deg) {
  for (std::size_t j = 0; j < kJoints; ++j)
    if (!(std::isfinite(position_deg[j]) && limits_[j].within(position_deg[j]))) return false;
  for (std::size_t j = 0; j < kJoints; ++j) state_[j] = JointMotion{position_deg[j], 0.0, 0.0};
  have_setpoint_ = false;
  limited_ = {};
  return true;
}

bool MotionEnvelope::at_rest() const {
  return std::all_of(state_.begin(), state_.end(), [](const JointMotion& s) {
    return s.velocity_deg_s == 0.0 && s.acceleration_deg_s2 == 0.0;
  });
}

const MotionState& MotionEnvelope::brake() {
  for (std::size_t j = 0; j < kJoints; ++j) {
    JointMotion& s = state_[j];
    if (envelope_detail::at_rest(s)) {
      s.velocity_deg_s = 0.0;
      s.acceleration_deg_s2 = 0.0;
    } else {
      const Interval b = dynamic_bounds(s, limits_[j], h_);
      s = advance(s, std::clamp(brake_choice(s, limits_[j], h_), b.lo, b.hi), h_);
    }
  }
  have_setpoint_ = false;  // what follows a stop is a new approach, not the old track
  limited_ = {};
  return state_;
}

const MotionState& MotionEnvelope::track(const JointVector& setpoint_deg) {
  const JointVector previous_setpoint = last_setpoint_;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const JointLimits& l = limits_[j];
    JointMotion& s = state_[j];
    limited_[j] = 0;
    const Interval b = dynamic_bounds(s, l, h_);
    const double x_brake = std::clamp(brake_choice(s, l, h_), b.lo, b.hi);
    const auto within = [&](double x) { return x >= b.lo && x <= b.hi; };
    const auto safe = [&](double x, double lo, double hi) {
      return can_stop_within(advance(s, x, h_), l, h_, lo, hi);
    };
    const double lo = l.min_position_deg, hi = l.max_position_deg;
    last_setpoint_[j] = std::numeric_limits<double>::quiet_NaN();
    if (!std::isfinite(setpoint_deg[j])) {
      s = advance(s, x_brake, h_);
      limited_[j] = kDynamics;
      continue;
    }
    const double r = std::clamp(setpoint_deg[j], l.soft_min_deg(), l.soft_max_deg());
    if (r != setpoint_deg[j]) limited_[j] |= kSoftPosition;
    // The period that lands exactly on r.
    const double x_land = ((r - s.position_deg) / h_ - s.velocity_deg_s) / h_;
    const bool on_track = have_setpoint_ && s.position_deg == previous_setpoint[j];
    last_setpoint_[j] = r;
    // Catching up, the joint must be able to stop short of the setpoint (a landing tolerance past it) in the
    // frame that moves with the setpoint's own velocity, so that a moving track is joined, not trailed. A
    // jump no joint could follow in a period is a new target at rest, not a motion.
    double track_velocity = 0.0;
    if (have_setpoint_ && std::isfinite(previous_setpoint[j])) {
      const double v = (r - previous_setpoint[j]) / h_;
      if (std::abs(v) <= l.max_velocity_deg_s) track_velocity = v;
    }
    JointLimits relative = l;  // relative speeds reach twice the limit; positions are bounded below
    relative.max_velocity_deg_s = 2.0 * l.max_velocity_deg_s;
    const bool upward = r > s.position_deg;
    const auto approaches = [&](double x) {
      const JointMotion n = advance(s, x, h_);
      const JointMotion rel{n.position_deg - r, n.velocity_deg_s - track_velocity, n.acceleration_deg_s2};
      const double inf = std::numeric_limits<double>::infinity();
      return upward ? can_stop_within(rel, relative, h_, -inf, kLandingTolerance)
                    : can_stop_within(rel, relative, h_, -kLandingTolerance, inf);
    };
    const auto ok = [&](double x) { return approaches(x) && safe(x, lo, hi); };
    const bool land = within(x_land) && (on_track ? safe(x_land, lo, hi) : ok(x_land));
    if (land) {
      const double v = (r - s.position_deg) / h_;
      s = JointMotion{r, v, x_land};
      continue;
    }
    limited_[j] |= kDynamics;
    double x = x_brake;
    if (r != s.position_deg) {
      const double x_far = upward ? b.hi : b.lo;
      if (ok(x_far)) {
        x = x_far;
      } else if (ok(x_brake)) {
        double good = x_brake, bad = x_far;  // the fastest approach that can still stop short of r
        for (int i = 0; i < 40; ++i) {
          const double mid = 0.5 * (good + bad);
          (ok(mid) ? good : bad) = mid;
        }
        x = good;
      }
    }
    // The invariant, checked once more: whatever was chosen must still be able to stop inside the limits.
    if (!safe(x, lo, hi)) x = x_brake;
    s = advance(s, x, h_);
  }
  have_setpoint_ = true;
  return state_;
}

}  // namespace rehab::safety
