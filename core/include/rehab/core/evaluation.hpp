// Scoring a mapper run against the real leg, as the paper's Tables I-III (docs/METRICS.md).
//
//   rehab::TrialRun run = rehab::run_online(model, rehab::MapperMode::kPaper, trial);  // causal replay
//   rehab::Scorer scorer;
//   scorer.add(*model, trial, run);    // any number of trials, pooled; each with the model that ran it
//   rehab::Summary s = scorer.summary();
//
// Comparison, per accepted arm cycle i (start s_i, end e_i, duration D_i): the curve restored from cycle i
// is played from e_i; it is "translated back by one cycle" and compared with the real leg of cycle i:
//   amplitude error(tau) = out(e_i + tau) - real(s_i + tau), for played setpoints with 0 <= tau < D_i;
//   phase error_i = tau_out(knee peak) - tau_real(knee peak) wrapped into (-D_i/2, D_i/2], s and % of D_i;
//   Table I: y'_i - y_i with y'_i = T x_i + b (the linear model, whatever the mode);
//   Table III original: t(real hip peak) - t(shoulder peak) in cycle i; output: t(played hip peak) -
//   t(shoulder peak of the arm cycle it is played in), both wrapped into (-D/2, D/2].
// Largest step: max over valid setpoints of |out(t_k) - out(t_prev)|, t_prev the previous valid setpoint's.
// Concurrent (no lag, what the patient's leg would feel): every played setpoint at time t against the real
// leg at the same t, error = out(t) - real(t); and per closed arm cycle c whose every sample has a setpoint,
// the played knee peak's time - the real knee peak's time, wrapped into (-D_c/2, D_c/2], % of D_c.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "rehab/core/model.hpp"
#include "rehab/core/online_mapper.hpp"

namespace rehab {

struct TrialRun {
  std::vector<LegSetpoint> setpoints;  // one per arm sample
  std::vector<MappedCycle> mapped;     // accepted cycles with their restorations
  std::vector<CycleSpan> closed;       // every closed cycle
  std::array<int, kCycleRejectCount> rejected{};
  int out_of_calibration = 0;  // accepted cycles played as the baseline curve because the arm was unusual
};

// Feeds the trial's arm channels through an OnlineMapper one sample at a time.
TrialRun run_online(std::shared_ptr<const Model> model, MapperMode mode, const Trial& trial);

// A recorded live output (e.g. the mapper's /rehab/leg/setpoints from a bag), one setpoint per arm sample,
// as a run the Scorer can score: validity, times and angles from `played`; the cycles (closed, mapped,
// rejections) and each setpoint's source_cycle from `replay`, the offline run_online of the same arm stream,
// whose cycles the live mapper's are when their outputs agree (setpoint_differences == 0). Throws InputError
// when the lengths differ.
TrialRun with_played_setpoints(const TrialRun& replay, const std::vector<LegSetpoint>& played);

// Setpoints of `a` and `b` (same length) that differ: in validity, or, when valid, in the bits of hip or
// knee.
std::size_t setpoint_differences(const std::vector<LegSetpoint>& a, const std::vector<LegSetpoint>& b);

// Of no samples: mean, std and mean_abs are NaN (std also of one sample): "n/a" in text, null in JSON.
struct Stat {
  double mean = 0.0;
  double std = 0.0;  // sample standard deviation
  double mean_abs = 0.0;
  std::size_t count = 0;
};

struct JointError {  // of no samples: NaN figures, as Stat
  double mean_deg = 0.0;
  double std_deg = 0.0;
  double rmse_deg = 0.0;
  std::size_t samples = 0;
};

struct CycleScore {
  std::string trial;
  long cycle = 0;
  double t_begin_s = 0.0;
  double duration_s = 0.0;
  double hip_rmse_deg = 0.0;
  double knee_rmse_deg = 0.0;
  double phase_error_s = 0.0;
  double phase_error_pct = 0.0;
  double arm_leg_original_s = 0.0;
  double arm_leg_output_s = 0.0;  // NaN when the next arm cycle did not close
  std::size_t samples = 0;
  bool out_of_calibration = false;  // its arm was unusual: the fallback curve was played
};

struct Summary {
  int cycles_used = 0;
  std::array<int, kCycleRejectCount> rejected{};
  int out_of_calibration = 0;
  Eigen::Vector4d table1_mean = Eigen::Vector4d::Zero();
  Eigen::Vector4d table1_std = Eigen::Vector4d::Zero();
  Stat phase_error_s, phase_error_pct;
  JointError hip, knee;
  Stat table3_original, table3_output;
  Stat cycle_original_s, cycle_output_s;       // durations: real arm cycles, and played output periods
  JointError hip_concurrent, knee_concurrent;  // out(t) - real(t) over every played setpoint
  Stat phase_concurrent_pct;                   // played knee peak - real knee peak, per closed arm cycle
  Stat knee_peak_concurrent_deg;               // played knee peak value - real (smoothed) one, same cycles
  // Largest |setpoint - previous valid setpoint| of each joint (deg) over every trial: what the actuator is
  // asked to move in one sample period (across a hold, from the value it held). 0 with fewer than 2.
  double max_step_hip_deg = 0.0;
  double max_step_knee_deg = 0.0;
  std::vector<CycleScore> cycles;
};

// Mean of `values` with its 95 % confidence interval (Student's t with n - 1 degrees of freedom); the
// interval is NaN for fewer than 2 values. Non-finite values are left out.
struct MeanCi {
  double mean = 0.0;
  double low = 0.0;
  double high = 0.0;
  std::size_t count = 0;
};
MeanCi mean_ci95(const std::vector<double>& values);

class Scorer final {
 public:
  // Scores one trial's run; the trial and model must be the ones the run was made from (in leave-one-out
  // every trial has its own model).
  void add(const Model& model, const Trial& trial, const TrialRun& run);
  Summary summary() const;

 private:
  Summary partial_;
  std::vector<double> hip_err_, knee_err_, phase_s_, phase_pct_, t3_orig_, t3_out_, dur_orig_, dur_out_;
  std::vector<double> hip_now_, knee_now_, phase_now_, knee_peak_now_;
  std::vector<Eigen::Vector4d> table1_;
};

}  // namespace rehab
