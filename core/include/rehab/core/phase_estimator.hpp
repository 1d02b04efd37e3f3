// A continuous estimate of the driving arm's gait phase, sample by sample, and the phase the leg curve is
// played at when the output is locked to it (mode whole-cycle-phase).
//
//   rehab::ArmPhaseLock lock(params.phase, shoulder_trough, shoulder_peak, cycle_s, model.phase_map);
//   for (each arm sample) {
//     double phase = lock.push(t, shoulder_deg, usable);    // in [0, 1], never decreasing in a cycle
//     if (closed an accepted cycle) lock.resync(trough, peak, duration);   // phase 0 = the cycle start
//     else if (closed a rejected cycle) lock.resync();
//   }
//
// Phase-portrait phase variable: with the shoulder angle normalised by its last cycle's centre and half
// range, x = (theta - centre) / half_range, and its low-passed rate normalised by the rate a sinusoid of that
// range and the last cycle's duration would have, v = rate * D / (2 pi half_range), the point (x, v) turns
// once per arm swing; psi = atan2(x, v) grows with the arm's phase whatever the pace. The estimate is the
// unwrapped turn of psi since the last cycle boundary, in cycles, so pace changes inside a cycle move the
// output at the arm's new pace instead of the last cycle's. The played phase follows the estimate with a
// rate that is never negative (never backwards), at most max_speed x the last cycle's mean rate, and that
// changes by at most one mean rate per follow_s seconds, so holds end and catch-ups start without a step;
// it stays in [0, 1] (the arm's cycle end is the segmenter's boundary, where everything resyncs to 0) and
// moves on at its rate through unusable samples. Pure and causal; no allocation.
#pragma once

#include <Eigen/Core>
#include <array>

#include "rehab/core/params.hpp"

namespace rehab {

// The portrait's turn is not uniform in time (a shoulder curve is not a sinusoid). Calibration learns, on
// a grid of kPhaseMapPoints portrait progress values j / (kPhaseMapPoints - 1), the mean fraction of the
// cycle's duration elapsed there; the played phase is this map at the estimate. Non-decreasing, 0 at 0, 1
// at 1.
inline constexpr int kPhaseMapPoints = 21;
Eigen::VectorXd identity_phase_map();

class PhaseMapLearner final {
 public:
  void add(double progress, double time_fraction);  // one sample of an accepted calibration cycle
  Eigen::VectorXd map() const;                      // empty grid points interpolate their neighbours

 private:
  std::array<double, kPhaseMapPoints> sum_{};
  std::array<int, kPhaseMapPoints> count_{};
};

class ArmPhaseLock final {
 public:
  // `shoulder_lo_deg`, `shoulder_hi_deg`, `cycle_s`: the normalisation before the first cycle closes (the
  // calibration's mean shoulder trough, peak and cycle duration).
  // `phase_map`: kPhaseMapPoints values (see PhaseMapLearner); empty = the identity.
  ArmPhaseLock(const PhaseParams& params, double shoulder_lo_deg, double shoulder_hi_deg, double cycle_s,
               const Eigen::VectorXd& phase_map = Eigen::VectorXd());

  // One arm sample; a NaN or rate-rejected shoulder leaves the estimate as it was while the played phase
  // goes on at its rate. Returns the played phase in [0, 1].
  double push(double t, double shoulder_deg, bool usable);
  // A cycle boundary of the segmenter at the sample just pushed: the phase restarts at 0. With the closed
  // cycle's shoulder trough and peak and its duration, the normalisation follows the arm (accepted cycles).
  void resync();
  void resync(double shoulder_lo_deg, double shoulder_hi_deg, double cycle_s);
  void reset();

  double phase() const { return played_; }
  double estimate() const { return progress_; }  // unwrapped portrait turn since the boundary, in cycles

 private:
  void set_normalisation(double lo, double hi, double cycle_s);

  double mapped(double progress) const;
  // Moves the played phase to time t toward mapped(progress_), within the bounds of PhaseParams.
  void advance(double t);

  PhaseParams params_;
  std::array<double, kPhaseMapPoints> map_{};
  double init_lo_, init_hi_, init_cycle_s_;
  double centre_ = 0.0, half_range_ = 1.0, cycle_s_ = 1.0;
  bool have_sample_ = false;
  double last_t_ = 0.0, last_theta_ = 0.0;
  double rate_ = 0.0;  // low-passed shoulder rate, deg/s
  bool have_psi_ = false;
  double psi_ = 0.0;
  double progress_ = 0.0;
  double played_ = 0.0;
  double speed_ = 1.0;  // the played phase's rate, cycles per second
  bool have_push_ = false;
  double last_push_t_ = 0.0;  // the last sample pushed, usable or not: the played phase moves on every one
};

}  // namespace rehab
