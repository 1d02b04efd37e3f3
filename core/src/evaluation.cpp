#include "rehab/core/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "rehab/core/error.hpp"

namespace rehab {

TrialRun run_online(std::shared_ptr<const Model> model, MapperMode mode, const Trial& trial) {
  OnlineMapper mapper(std::move(model), mode);
  TrialRun run;
  run.setpoints.reserve(trial.size());
  const auto& sh = trial.angle(Channel::kShoulder);
  const auto& el = trial.angle(Channel::kElbow);
  for (std::size_t i = 0; i < trial.size(); ++i) {
    MapperStep step = mapper.push({trial.time_s[i], sh[i], el[i]});
    run.setpoints.push_back(step.setpoint);
    if (step.closed) run.closed.push_back(*step.closed);
    if (step.mapped) run.mapped.push_back(std::move(*step.mapped));
  }
  run.rejected = mapper.rejected();
  run.out_of_calibration = mapper.out_of_calibration();
  return run;
}

TrialRun with_played_setpoints(const TrialRun& replay, const std::vector<LegSetpoint>& played) {
  require(played.size() == replay.setpoints.size(),
          "recorded output: " + std::to_string(played.size()) + " setpoints for " +
              std::to_string(replay.setpoints.size()) + " arm samples");
  TrialRun run = replay;
  for (std::size_t i = 0; i < played.size(); ++i) {
    LegSetpoint& sp = run.setpoints[i];
    const long cycle = sp.source_cycle;
    sp = played[i];
    sp.source_cycle = cycle;
  }
  return run;
}

std::size_t setpoint_differences(const std::vector<LegSetpoint>& a, const std::vector<LegSetpoint>& b) {
  require(a.size() == b.size(), "setpoint_differences: " + std::to_string(a.size()) + " vs " +
                                    std::to_string(b.size()) + " setpoints");
  auto same_bits = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool differ =
        a[i].valid != b[i].valid ||
        (a[i].valid && (!same_bits(a[i].hip_deg, b[i].hip_deg) || !same_bits(a[i].knee_deg, b[i].knee_deg)));
    n += differ ? 1 : 0;
  }
  return n;
}

namespace {

// No data, no figure: the mean of nothing and the spread of fewer than two are NaN (printed n/a, JSON null),
// never a 0 that reads as a perfect score.
Stat stat_of(const std::vector<double>& v) {
  Stat s;
  s.count = v.size();
  if (v.empty()) {
    s.mean = s.std = s.mean_abs = std::nan("");
    return s;
  }
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double abs_sum = 0.0;
  for (double x : v) abs_sum += std::abs(x);
  s.mean_abs = abs_sum / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : std::nan("");
  return s;
}

JointError joint_error_of(const std::vector<double>& err) {
  const Stat s = stat_of(err);
  JointError j;
  j.mean_deg = s.mean;
  j.std_deg = s.std;
  j.samples = s.count;
  double ss = 0.0;
  for (double e : err) ss += e * e;
  j.rmse_deg = err.empty() ? std::nan("") : std::sqrt(ss / static_cast<double>(err.size()));
  return j;
}

// Linear interpolation of a uniformly sampled channel at trial time t; NaN outside or across a gap.
double sample_at(const std::vector<double>& v, double rate_hz, double t) {
  const double pos = t * rate_hz;
  if (pos < 0.0 || pos > static_cast<double>(v.size() - 1)) return std::nan("");
  auto i = static_cast<std::size_t>(pos);
  if (i >= v.size() - 1) return v.back();
  const double f = pos - static_cast<double>(i);
  return v[i] + f * (v[i + 1] - v[i]);
}

double wrap_half(double dt, double period) {
  if (!(period > 0.0)) return dt;
  dt = std::fmod(dt, period);
  if (dt > 0.5 * period) dt -= period;
  if (dt <= -0.5 * period) dt += period;
  return dt;
}

}  // namespace

MeanCi mean_ci95(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  MeanCi r;
  r.count = v.size();
  if (v.empty()) return r;
  for (double x : v) r.mean += x;
  r.mean /= static_cast<double>(v.size());
  if (v.size() < 2) {
    r.low = r.high = std::nan("");
    return r;
  }
  double ss = 0.0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  const double se = std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
  // Two-sided 97.5 % quantiles of Student's t for 1..30 degrees of freedom; the normal's beyond.
  static constexpr double kT[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                    2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                    2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  const std::size_t df = v.size() - 1;
  const double t = df <= 30 ? kT[df - 1] : 1.96;
  r.low = r.mean - t * se;
  r.high = r.mean + t * se;
  return r;
}

void Scorer::add(const Model& model, const Trial& trial, const TrialRun& run) {
  const auto masks = usable_masks(trial, model.rate_bounds, model.params.rate_filter);
  const auto& hip = trial.angle(Channel::kHip);
  const auto& knee = trial.angle(Channel::kKnee);
  const int w = model.params.features.smoothing_samples;
  for (std::size_t c = 0; c < kCycleRejectCount; ++c) partial_.rejected[c] += run.rejected[c];
  partial_.out_of_calibration += run.out_of_calibration;

  const LegSetpoint* before = nullptr;
  for (const LegSetpoint& sp : run.setpoints) {
    if (!sp.valid) continue;
    if (before) {
      partial_.max_step_hip_deg = std::max(partial_.max_step_hip_deg, std::abs(sp.hip_deg - before->hip_deg));
      partial_.max_step_knee_deg =
          std::max(partial_.max_step_knee_deg, std::abs(sp.knee_deg - before->knee_deg));
    }
    before = &sp;
  }

  // Concurrent: what is played at t against the leg at t.
  for (std::size_t i = 0; i < run.setpoints.size() && i < trial.size(); ++i) {
    const LegSetpoint& sp = run.setpoints[i];
    if (!sp.valid || !std::isfinite(hip[i]) || !std::isfinite(knee[i])) continue;
    hip_now_.push_back(sp.hip_deg - hip[i]);
    knee_now_.push_back(sp.knee_deg - knee[i]);
  }
  for (const CycleSpan& c : run.closed) {
    const std::size_t n = c.end - c.begin;
    if (n < 2 || c.end > trial.size()) continue;
    bool complete = true, knee_any = false;
    double out_peak = -INFINITY;
    std::size_t out_peak_i = c.begin;
    for (std::size_t i = c.begin; i < c.end && complete; ++i) {
      complete = run.setpoints[i].valid && std::isfinite(knee[i]);
      knee_any = knee_any || masks[3][i];
      if (complete && run.setpoints[i].knee_deg > out_peak) {
        out_peak = run.setpoints[i].knee_deg;
        out_peak_i = i;
      }
    }
    if (!complete || !knee_any) continue;
    const MinMax real_knee = smoothed_min_max({&knee[c.begin], &masks[3][c.begin], n}, w);
    const double D = c.duration();
    const double dt = trial.time_s[out_peak_i] - (c.t_begin + real_knee.max_phase * D);
    phase_now_.push_back(100.0 * wrap_half(dt, D) / D);
    knee_peak_now_.push_back(out_peak - real_knee.max_value);
  }

  // Setpoints grouped by the cycle whose restoration they play.
  std::map<long, std::vector<std::size_t>> played;
  for (std::size_t i = 0; i < run.setpoints.size(); ++i)
    if (run.setpoints[i].valid) played[run.setpoints[i].source_cycle].push_back(i);

  for (std::size_t k = 0; k < run.mapped.size(); ++k) {
    const MappedCycle& mc = run.mapped[k];
    const std::size_t b = mc.span.begin, n = mc.span.end - mc.span.begin;
    bool leg_ok = true;
    for (std::size_t i = b; i < mc.span.end && leg_ok; ++i)
      leg_ok = std::isfinite(hip[i]) && std::isfinite(knee[i]);
    bool hip_any = false, knee_any = false;
    for (std::size_t i = b; i < mc.span.end; ++i) {
      hip_any = hip_any || masks[2][i];
      knee_any = knee_any || masks[3][i];
    }
    if (!leg_ok || !hip_any || !knee_any) {
      ++partial_.rejected[static_cast<std::size_t>(CycleReject::kLegGap)];
      continue;
    }
    const Extremes real = leg_features(smoothed_min_max({&hip[b], &masks[2][b], n}, w),
                                       smoothed_min_max({&knee[b], &masks[3][b], n}, w));
    const double D = mc.span.duration();
    CycleScore cs;
    cs.trial = trial.name;
    cs.cycle = mc.id;
    cs.t_begin_s = mc.span.t_begin;
    cs.duration_s = D;
    cs.out_of_calibration = mc.restored.out_of_calibration;

    double hip_ss = 0.0, knee_ss = 0.0;
    double out_hip_peak_t = std::nan(""), out_hip_peak = -INFINITY;
    const auto it = played.find(mc.id);
    if (it != played.end()) {
      for (std::size_t i : it->second) {
        const LegSetpoint& sp = run.setpoints[i];
        if (sp.hip_deg > out_hip_peak) {
          out_hip_peak = sp.hip_deg;
          out_hip_peak_t = sp.t;
        }
        const double tau = sp.t - mc.start_t;
        if (tau < 0.0 || tau >= D) continue;
        const double rh = sample_at(hip, trial.rate_hz, mc.span.t_begin + tau);
        const double rk = sample_at(knee, trial.rate_hz, mc.span.t_begin + tau);
        if (!std::isfinite(rh) || !std::isfinite(rk)) continue;
        hip_err_.push_back(sp.hip_deg - rh);
        knee_err_.push_back(sp.knee_deg - rk);
        hip_ss += hip_err_.back() * hip_err_.back();
        knee_ss += knee_err_.back() * knee_err_.back();
        ++cs.samples;
      }
    }
    if (cs.samples == 0) continue;  // the trial ended before this cycle's restoration played
    ++partial_.cycles_used;
    table1_.push_back(model.map.apply(mc.arm.value) - real.value);
    cs.hip_rmse_deg = std::sqrt(hip_ss / static_cast<double>(cs.samples));
    cs.knee_rmse_deg = std::sqrt(knee_ss / static_cast<double>(cs.samples));

    const double tau_out = mc.restored.curve.knee.argmax() * mc.restored.period_s;
    const double tau_real = real.phase[2] * D;
    // Circular: a peak just after the boundary is close to one just before it.
    cs.phase_error_s = wrap_half(tau_out - tau_real, D);
    cs.phase_error_pct = 100.0 * cs.phase_error_s / D;
    phase_s_.push_back(cs.phase_error_s);
    phase_pct_.push_back(cs.phase_error_pct);

    cs.arm_leg_original_s = wrap_half((real.phase[1] - mc.arm.phase[1]) * D, D);
    t3_orig_.push_back(cs.arm_leg_original_s);
    dur_orig_.push_back(D);
    dur_out_.push_back(mc.restored.period_s);

    cs.arm_leg_output_s = std::nan("");
    if (k + 1 < run.mapped.size() && run.mapped[k + 1].span.begin == mc.span.end &&
        std::isfinite(out_hip_peak_t)) {
      const MappedCycle& next = run.mapped[k + 1];
      const double Dn = next.span.duration();
      const double shoulder_peak_t = next.span.t_begin + next.arm.phase[1] * Dn;
      cs.arm_leg_output_s = wrap_half(out_hip_peak_t - shoulder_peak_t, Dn);
      t3_out_.push_back(cs.arm_leg_output_s);
    }
    partial_.cycles.push_back(cs);
  }
}

Summary Scorer::summary() const {
  Summary s = partial_;
  if (!table1_.empty()) {
    for (int j = 0; j < 4; ++j) {
      std::vector<double> col;
      col.reserve(table1_.size());
      for (const auto& r : table1_) col.push_back(r[j]);
      const Stat st = stat_of(col);
      s.table1_mean[j] = st.mean;
      s.table1_std[j] = st.std;
    }
  }
  s.phase_error_s = stat_of(phase_s_);
  s.phase_error_pct = stat_of(phase_pct_);
  s.hip = joint_error_of(hip_err_);
  s.knee = joint_error_of(knee_err_);
  s.table3_original = stat_of(t3_orig_);
  s.table3_output = stat_of(t3_out_);
  s.cycle_original_s = stat_of(dur_orig_);
  s.cycle_output_s = stat_of(dur_out_);
  s.hip_concurrent = joint_error_of(hip_now_);
  s.knee_concurrent = joint_error_of(knee_now_);
  s.phase_concurrent_pct = stat_of(phase_now_);
  s.knee_peak_concurrent_deg = stat_of(knee_peak_now_);
  return s;
}

}  // namespace rehab
