#include "rehab/core/online_mapper.hpp"

#include <algorithm>
#include <cmath>

#include "rehab/core/hand_over.hpp"

namespace rehab {

namespace {

// Mean over calibration cycles of column hi - column lo of the [x y] features (0 when there are none).
double mean_range(const Model& m, int lo, int hi) {
  if (m.calibration_features.rows() == 0) return 0.0;
  return (m.calibration_features.col(hi) - m.calibration_features.col(lo)).mean();
}

// Mean over calibration cycles of (column lo + column hi) / 2: a channel's mean mid-range.
double mean_mid(const Model& m, int lo, int hi) {
  if (m.calibration_features.rows() == 0) return 0.0;
  return 0.5 * (m.calibration_features.col(hi) + m.calibration_features.col(lo)).mean();
}

double mean_of(const Model& m, int col, double fallback) {
  return m.calibration_features.rows() == 0 ? fallback : m.calibration_features.col(col).mean();
}

}  // namespace

bool plays_by_phase(const Model& model, MapperMode mode) {
  return mode == MapperMode::kWholeCyclePhase ||
         (mode == MapperMode::kWholeCycle && model.whole_cycle_play.by_phase);
}

ArmPhaseLock make_phase_lock(const Model& model) {
  return ArmPhaseLock(model.params.phase, mean_of(model, 0, -1.0), mean_of(model, 1, 1.0),
                      model.mean_cycle_s > 0.0 ? model.mean_cycle_s : 1.0, model.phase_map);
}

OnlineMapper::OnlineMapper(std::shared_ptr<const Model> model, MapperMode mode)
    : model_(std::move(model)),
      mode_(mode),
      by_phase_(plays_by_phase(*model_, mode)),
      shoulder_gate_(model_->rate_bounds[0], model_->params.rate_filter.max_hold_s),
      elbow_gate_(model_->rate_bounds[1], model_->params.rate_filter.max_hold_s),
      segmenter_(model_->params.segmentation),
      phase_lock_(make_phase_lock(*model_)) {
  calibration_amplitude_ = {mean_range(*model_, 0, 1), mean_range(*model_, 2, 3)};
  calibration_mid_ = {mean_mid(*model_, 0, 1), mean_mid(*model_, 2, 3)};
  // Room for the longest acceptable cycle at twice the calibration rate; longer cycles are rejected anyway.
  capacity_ = static_cast<std::size_t>(
                  std::ceil(2.0 * (model_->params.segmentation.max_cycle_s + 0.5) * model_->rate_hz)) +
              4;
  shoulder_.resize(capacity_);
  elbow_.resize(capacity_);
  shoulder_ok_.resize(capacity_);
  elbow_ok_.resize(capacity_);
  scratch_sh_.resize(capacity_);
  scratch_el_.resize(capacity_);
  scratch_sh_ok_.resize(capacity_);
  scratch_el_ok_.resize(capacity_);
  segmenter_.reserve_window(
      static_cast<std::size_t>(std::ceil(2.0 * model_->params.segmentation.window_s * model_->rate_hz)) + 4);
}

void OnlineMapper::reset() {
  shoulder_gate_.reset();
  elbow_gate_.reset();
  segmenter_.reset();
  playing_.reset();
  previous_.reset();
  hand_over_ = HandOver{};
  last_.reset();
  last_phase_ = 0.0;
  last_valid_ = false;
  pushed_ = 0;
  next_cycle_id_ = 0;
  rejected_.fill(0);
  accepted_ = 0;
  out_of_calibration_ = 0;
  phase_lock_.reset();
  session_amplitude_sum_ = {};
  session_mid_sum_ = {};
  amplitude_cycles_ = 0;
  arm_scale_ = {1.0, 1.0};
  arm_shift_ = {0.0, 0.0};
}

void OnlineMapper::seed(const LegOutput& previous) {
  last_ = previous;
  last_valid_ = true;
  hand_over_ = HandOver{};
  previous_.reset();
}

void OnlineMapper::adapt_amplitude(ArmCycle& arm, Eigen::Vector4d& features) {
  const AmplitudeParams& p = model_->params.amplitude;
  if (p.adapt_cycles <= 0) return;
  if (amplitude_cycles_ < p.adapt_cycles) {
    session_amplitude_sum_[0] += features[1] - features[0];
    session_amplitude_sum_[1] += features[3] - features[2];
    session_mid_sum_[0] += 0.5 * (features[0] + features[1]);
    session_mid_sum_[1] += 0.5 * (features[2] + features[3]);
    if (++amplitude_cycles_ == p.adapt_cycles) {
      for (std::size_t c = 0; c < 2; ++c) {
        const double session = session_amplitude_sum_[c] / p.adapt_cycles;
        arm_scale_[c] = session > 1e-6 && calibration_amplitude_[c] > 1e-6
                            ? std::clamp(calibration_amplitude_[c] / session, 1.0 / p.max_scale, p.max_scale)
                            : 1.0;
        if (p.adapt_offset == 1 && model_->calibration_features.rows() > 0)
          arm_shift_[c] = calibration_mid_[c] - session_mid_sum_[c] / p.adapt_cycles;
      }
    }
  }
  Eigen::VectorXd* curves[2] = {&arm.shoulder_curve, &arm.elbow_curve};
  for (std::size_t c = 0; c < 2; ++c) {
    if ((arm_scale_[c] == 1.0 && arm_shift_[c] == 0.0) || curves[c]->size() == 0) continue;
    // Scaled about the cycle's own mean, then shifted: the shift moves the session's offset, not its swing.
    const double mean = curves[c]->mean();
    const double scale = arm_scale_[c], shift = arm_shift_[c];
    curves[c]->array() = mean + shift + scale * (curves[c]->array() - mean);
    const auto j = static_cast<Eigen::Index>(2 * c);
    features[j] = mean + shift + scale * (features[j] - mean);
    features[j + 1] = mean + shift + scale * (features[j + 1] - mean);
  }
}

std::string_view to_string(MapperStatus status) {
  switch (status) {
    case MapperStatus::kWarmup:
      return "warmup";
    case MapperStatus::kPlaying:
      return "playing";
    case MapperStatus::kHoldNoArmCycle:
      return "hold_no_arm_cycle";
  }
  return "unknown";
}

LegSetpoint OnlineMapper::setpoint_at(double t) const {
  LegSetpoint sp;
  sp.t = t;
  if (!playing_ || !(playing_->restored.period_s > 0.0)) return sp;
  if (t - playing_->start_t > model_->params.segmentation.max_cycle_s) {
    sp.status = MapperStatus::kHoldNoArmCycle;
    return sp;
  }
  sp.status = MapperStatus::kPlaying;
  sp.phase = by_phase_ ? phase_lock_.phase() : (t - playing_->start_t) / playing_->restored.period_s;
  sp.hip_deg = playing_->restored.curve.hip.evaluate(sp.phase);
  sp.knee_deg = playing_->restored.curve.knee.evaluate(sp.phase);
  sp.valid = std::isfinite(sp.hip_deg) && std::isfinite(sp.knee_deg);
  sp.source_cycle = playing_->id;
  return sp;
}

void OnlineMapper::start_hand_over(double t, bool new_curve, const MappedCycle* old_curve) {
  const bool had_blend = hand_over_.from != HandOverFrom::kNone;
  hand_over_ = HandOver{};
  hand_over_.t0 = t;
  if (!last_ || !(model_->params.blend.hand_over_s > 0.0)) return;  // from nothing: the soft start's job
  hand_over_.carried = *last_;
  if (!last_valid_) {  // the actuator held the last value: resume from it at rest
    hand_over_.from = HandOverFrom::kCarried;
    hand_over_.carried.hip_deg_s = 0.0;
    hand_over_.carried.knee_deg_s = 0.0;
  } else if (new_curve && !had_blend && old_curve && old_curve->restored.period_s > 0.0) {
    hand_over_.from = HandOverFrom::kCurve;  // the old curve played on, at its own pace
    hand_over_.curve = old_curve;
    hand_over_.curve_phase = last_phase_;
    hand_over_.curve_t = last_->t;
  } else {
    hand_over_.from = HandOverFrom::kCarried;  // a seed, or a blend cut short: value and slope carried on
  }
}

void OnlineMapper::old_side(double t, double& hip, double& knee) const {
  if (hand_over_.from == HandOverFrom::kCurve) {
    const RestoredCycle& old = hand_over_.curve->restored;
    const double phase = hand_over_.curve_phase + (t - hand_over_.curve_t) / old.period_s;
    hip = old.curve.hip.evaluate(phase);
    knee = old.curve.knee.evaluate(phase);
  } else {
    const LegOutput& c = hand_over_.carried;
    hip = carried_on(c.hip_deg, c.hip_deg_s, c.t, t);
    knee = carried_on(c.knee_deg, c.knee_deg_s, c.t, t);
  }
}

LegSetpoint OnlineMapper::continued(LegSetpoint sp, const MappedCycle* old_curve, bool new_curve) {
  if (!sp.valid) {
    hand_over_.from = HandOverFrom::kNone;
    last_valid_ = false;
    return sp;
  }
  if (new_curve || !last_valid_) start_hand_over(sp.t, new_curve, old_curve);
  const double tau = model_->params.blend.hand_over_s;
  if (hand_over_.from != HandOverFrom::kNone && sp.t - hand_over_.t0 >= tau)
    hand_over_.from = HandOverFrom::kNone;
  if (hand_over_.from != HandOverFrom::kNone) {
    double hip = 0.0, knee = 0.0;
    old_side(sp.t, hip, knee);
    sp.hip_deg = hand_over_blend(sp.hip_deg, hip, sp.t, hand_over_.t0, tau);
    sp.knee_deg = hand_over_blend(sp.knee_deg, knee, sp.t, hand_over_.t0, tau);
  }
  LegOutput out{sp.t, sp.hip_deg, sp.knee_deg, 0.0, 0.0};
  if (last_valid_ && last_ && sp.t > last_->t) {
    out.hip_deg_s = (sp.hip_deg - last_->hip_deg) / (sp.t - last_->t);
    out.knee_deg_s = (sp.knee_deg - last_->knee_deg) / (sp.t - last_->t);
  }
  last_ = out;
  last_phase_ = sp.phase;
  last_valid_ = true;
  return sp;
}

MapperStep OnlineMapper::push(const ArmSample& s) {
  MapperStep step;
  const bool sh_ok = shoulder_gate_.accept(s.t, s.shoulder_deg);
  const bool el_ok = elbow_gate_.accept(s.t, s.elbow_deg);
  const std::size_t slot = pushed_ % capacity_;
  shoulder_[slot] = s.shoulder_deg;
  elbow_[slot] = s.elbow_deg;
  shoulder_ok_[slot] = sh_ok;
  elbow_ok_[slot] = el_ok;
  ++pushed_;

  phase_lock_.push(s.t, s.shoulder_deg, sh_ok);
  const std::size_t wiggles_before = segmenter_.wiggles();
  step.closed = segmenter_.push(s.t, s.shoulder_deg, sh_ok && el_ok);
  rejected_[static_cast<std::size_t>(CycleReject::kTooShort)] +=
      static_cast<int>(segmenter_.wiggles() - wiggles_before);

  if (step.closed) {
    CycleSpan span = *step.closed;
    const long id = next_cycle_id_++;
    const std::size_t n = span.end - span.begin;
    if (span.reject == CycleReject::kNone && n >= capacity_) span.reject = CycleReject::kTooLong;
    if (span.reject == CycleReject::kNone) {
      bool sh_any = false, el_any = false;
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t src = (span.begin + k) % capacity_;
        scratch_sh_[k] = shoulder_[src];
        scratch_el_[k] = elbow_[src];
        scratch_sh_ok_[k] = shoulder_ok_[src];
        scratch_el_ok_[k] = elbow_ok_[src];
        sh_any = sh_any || shoulder_ok_[src];
        el_any = el_any || elbow_ok_[src];
      }
      if (!sh_any || !el_any) span.reject = CycleReject::kDisturbed;
    }
    ArmCycle arm;
    const int count = model_->params.reference.curve_samples;
    // An elbow gap the shoulder-driven segmenter did not see: rejected, exactly as extract_cycles does.
    if (span.reject == CycleReject::kNone &&
        (!time_normalise(scratch_sh_.data(), n, count, arm.shoulder_curve) ||
         !time_normalise(scratch_el_.data(), n, count, arm.elbow_curve))) {
      span.reject = CycleReject::kGap;
    }
    step.closed->reject = span.reject;
    if (span.reject != CycleReject::kNone) {
      ++rejected_[static_cast<std::size_t>(span.reject)];
      phase_lock_.resync();
    } else {
      ++accepted_;
      MappedCycle mapped;
      mapped.id = id;
      mapped.span = span;
      mapped.arm = arm_extremes(scratch_sh_.data(), scratch_sh_ok_.data(), scratch_el_.data(),
                                scratch_el_ok_.data(), n, model_->params.features.smoothing_samples);
      arm.features = mapped.arm.value;
      arm.duration_s = span.duration();
      phase_lock_.resync(mapped.arm.value[0], mapped.arm.value[1], arm.duration_s);
      adapt_amplitude(arm, arm.features);
      mapped.restored = restore(*model_, mode_, arm);
      if (mapped.restored.out_of_calibration) ++out_of_calibration_;
      mapped.start_t = span.t_end;
      previous_ = std::move(playing_);
      playing_ = mapped;
      step.mapped = std::move(mapped);
    }
  }
  // A new curve; played by phase, any closed cycle (the phase resyncs, the played phase jumps).
  const bool phase_jump = by_phase_ && step.closed && !step.mapped;
  const MappedCycle* old_curve =
      step.mapped ? (previous_ ? &*previous_ : nullptr) : (phase_jump && playing_ ? &*playing_ : nullptr);
  step.setpoint = continued(setpoint_at(s.t), old_curve, step.mapped.has_value() || phase_jump);
  return step;
}

}  // namespace rehab
