#include "rehab/core/phase_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace rehab {

namespace {
constexpr double kTwoPi = 6.283185307179586;

double wrap_pi(double a) {
  a = std::fmod(a + 0.5 * kTwoPi, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a - 0.5 * kTwoPi;
}
}  // namespace

Eigen::VectorXd identity_phase_map() { return Eigen::VectorXd::LinSpaced(kPhaseMapPoints, 0.0, 1.0); }

void PhaseMapLearner::add(double progress, double time_fraction) {
  if (!std::isfinite(progress) || !std::isfinite(time_fraction)) return;
  const double pos = std::clamp(progress, 0.0, 1.0) * (kPhaseMapPoints - 1);
  const auto j = static_cast<std::size_t>(std::lround(pos));
  sum_[j] += time_fraction;
  ++count_[j];
}

Eigen::VectorXd PhaseMapLearner::map() const {
  Eigen::VectorXd g = identity_phase_map();
  std::array<bool, kPhaseMapPoints> known{};
  for (int j = 1; j + 1 < kPhaseMapPoints; ++j) {
    known[j] = count_[j] > 0;
    if (known[j]) g[j] = sum_[j] / count_[j];
  }
  known[0] = known[kPhaseMapPoints - 1] = true;  // the cycle's boundaries: 0 and 1 by definition
  g[0] = 0.0;
  g[kPhaseMapPoints - 1] = 1.0;
  for (int j = 1; j + 1 < kPhaseMapPoints; ++j) {
    if (known[j]) continue;
    int a = j - 1, b = j + 1;
    while (!known[b]) ++b;
    g[j] = g[a] + (g[b] - g[a]) * (j - a) / static_cast<double>(b - a);
    known[j] = true;
  }
  for (int j = 1; j < kPhaseMapPoints; ++j) g[j] = std::clamp(g[j], g[j - 1], 1.0);  // non-decreasing
  return g;
}

ArmPhaseLock::ArmPhaseLock(const PhaseParams& params, double shoulder_lo_deg, double shoulder_hi_deg,
                           double cycle_s, const Eigen::VectorXd& phase_map)
    : params_(params), init_lo_(shoulder_lo_deg), init_hi_(shoulder_hi_deg), init_cycle_s_(cycle_s) {
  const Eigen::VectorXd g = phase_map.size() == kPhaseMapPoints ? phase_map : identity_phase_map();
  for (int j = 0; j < kPhaseMapPoints; ++j) map_[static_cast<std::size_t>(j)] = g[j];
  set_normalisation(init_lo_, init_hi_, init_cycle_s_);
  speed_ = 1.0 / cycle_s_;
}

double ArmPhaseLock::mapped(double progress) const {
  const double pos = std::clamp(progress, 0.0, 1.0) * (kPhaseMapPoints - 1);
  const auto j = std::min(static_cast<std::size_t>(pos), static_cast<std::size_t>(kPhaseMapPoints - 2));
  return map_[j] + (pos - static_cast<double>(j)) * (map_[j + 1] - map_[j]);
}

void ArmPhaseLock::set_normalisation(double lo, double hi, double cycle_s) {
  // A degenerate cycle (flat arm, zero duration) keeps the previous normalisation.
  if (!(std::isfinite(lo) && std::isfinite(hi) && hi - lo > 1e-6 && cycle_s > 1e-6)) return;
  centre_ = 0.5 * (lo + hi);
  half_range_ = 0.5 * (hi - lo);
  cycle_s_ = cycle_s;
}

void ArmPhaseLock::reset() {
  const auto map = map_;
  *this = ArmPhaseLock(params_, init_lo_, init_hi_, init_cycle_s_);
  map_ = map;
}

void ArmPhaseLock::resync() {
  progress_ = 0.0;
  played_ = 0.0;
  // The new cycle starts at its mean pace: the hand-over blend joins it to what played before, so its own
  // start needs no ramp from rest.
  speed_ = 1.0 / cycle_s_;
}

void ArmPhaseLock::resync(double shoulder_lo_deg, double shoulder_hi_deg, double cycle_s) {
  set_normalisation(shoulder_lo_deg, shoulder_hi_deg, cycle_s);
  resync();
}

void ArmPhaseLock::advance(double t) {
  const double dt = have_push_ ? t - last_push_t_ : 0.0;
  have_push_ = true;
  last_push_t_ = t;
  if (!(dt > 0.0)) return;
  const double nominal = 1.0 / cycle_s_;  // cycles per second at the last cycle's pace
  const double target = mapped(progress_);
  if (!(params_.follow_s > 0.0)) {  // the former play: straight to the estimate within the step bound
    speed_ = nominal;
    played_ = std::clamp(target, played_, std::min(1.0, played_ + params_.max_speed * nominal * dt));
    return;
  }
  // The rate that would close the gap to the estimate in follow_s, within [0, max_speed] mean rates, reached
  // by a rate that changes by at most one mean rate per follow_s: a hold (estimate behind) brakes, a
  // catch-up speeds up, neither steps. Never backwards, never past 1 (the cycle's end pose, which is its
  // start pose: the series is periodic).
  const double wanted =
      std::clamp(nominal + (target - played_) / params_.follow_s, 0.0, params_.max_speed * nominal);
  const double max_change = nominal * dt / params_.follow_s;
  speed_ += std::clamp(wanted - speed_, -max_change, max_change);
  played_ = std::min(1.0, played_ + speed_ * dt);
}

double ArmPhaseLock::push(double t, double shoulder_deg, bool usable) {
  // A NaN or rate-rejected shoulder leaves the estimate where it was, but the played phase goes on at its
  // rate: holding it there and jumping when the next usable sample came was the largest setpoint step of
  // this mode (docs/ACCURACY.md, "Phase-indexed play without steps").
  if (!usable || !std::isfinite(shoulder_deg)) {
    advance(t);
    return played_;
  }
  if (!have_sample_) {
    have_sample_ = true;
    last_t_ = t;
    last_theta_ = shoulder_deg;
    advance(t);
    return played_;
  }
  const double dt = t - last_t_;
  if (!(dt > 0.0)) return played_;
  // First-order low-pass of the backward-difference rate: the portrait needs a smooth velocity axis.
  const double alpha = dt / (params_.rate_time_constant_s + dt);
  rate_ += alpha * ((shoulder_deg - last_theta_) / dt - rate_);
  last_t_ = t;
  last_theta_ = shoulder_deg;

  const double x = (shoulder_deg - centre_) / half_range_;
  const double v = rate_ * cycle_s_ / (kTwoPi * half_range_);
  const double psi = std::atan2(x, v);
  if (have_psi_) progress_ += wrap_pi(psi - psi_) / kTwoPi;
  psi_ = psi;
  have_psi_ = true;

  advance(t);
  return played_;
}

}  // namespace rehab
