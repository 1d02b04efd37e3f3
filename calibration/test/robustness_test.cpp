// Robustness of the default (best measured) mode on real trials altered the way a patient's arm differs
// from the calibration walking: pace changes mid-trial, smaller or larger arm swing, two arm swings per
// stride, an arm held still. Each case asserts a bounded error or the out-of-calibration flag / hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/load.hpp"

namespace rehab {
namespace {

std::string bandai(const std::string& style, int i) {
  return std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_" + style + "_00" + std::to_string(i) +
         ".bvh";
}

std::shared_ptr<const Model> model_on_normal_1_to_7() {
  static const auto model = [] {
    std::vector<Trial> trials;
    for (int i = 1; i <= 7; ++i) trials.push_back(io::load_trial(bandai("normal", i), io::LoadOptions{}));
    return std::make_shared<const Model>(calibration::calibrate(trials, MethodParams{}).model);
  }();
  return model;
}

Trial held_out() { return io::load_trial(bandai("normal", 8), io::LoadOptions{}); }

Summary score(const Trial& t, MapperMode mode = MethodParams{}.mode,
              std::shared_ptr<const Model> model = model_on_normal_1_to_7()) {
  Scorer scorer;
  scorer.add(*model, t, run_online(model, mode, t));
  return scorer.summary();
}

double interpolate(const std::vector<double>& v, double rate_hz, double t) {
  const double pos = std::clamp(t * rate_hz, 0.0, static_cast<double>(v.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(pos), v.size() - 2);
  return v[i] + (pos - static_cast<double>(i)) * (v[i + 1] - v[i]);
}

// After `from_s` the whole body moves `speed` times faster (or slower): a change of pace mid-trial.
Trial change_pace(const Trial& in, double from_s, double speed) {
  Trial out = in;
  out.time_s.clear();
  for (auto& ch : out.angles_deg) ch.clear();
  const double end = in.duration_s();
  for (std::size_t i = 0;; ++i) {
    const double t = static_cast<double>(i) / in.rate_hz;
    const double source = t < from_s ? t : from_s + (t - from_s) * speed;
    if (source > end) break;
    out.time_s.push_back(t);
    for (std::size_t c = 0; c < kChannelCount; ++c)
      out.angles_deg[c].push_back(interpolate(in.angles_deg[c], in.rate_hz, source));
  }
  out.foot_strikes_s.clear();
  return out;
}

Trial scale_arm(Trial t, double factor) {
  for (Channel c : {Channel::kShoulder, Channel::kElbow}) {
    auto& v = t.angle(c);
    double mean = 0.0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    for (double& x : v) x = mean + factor * (x - mean);
  }
  return t;
}

const Summary& nominal() {
  static const Summary s = score(held_out());
  return s;
}

TEST(Robustness, NominalHeldOutTrialIsAccurate) {
  EXPECT_GE(nominal().cycles_used, 5);
  EXPECT_LT(nominal().hip.rmse_deg, 8.0);
  EXPECT_LT(nominal().knee.rmse_deg, 10.0);
}

class PaceChange : public ::testing::TestWithParam<double> {};

TEST_P(PaceChange, OutputFollowsThePaceOrIsFlagged) {
  const Summary s = score(change_pace(held_out(), 3.0, GetParam()));
  ASSERT_GE(s.cycles_used + s.out_of_calibration, 3);
  // The output period follows the arm: no phase error accumulates after the change.
  EXPECT_LT(s.phase_error_pct.mean_abs, 10.0);
  EXPECT_LT(s.hip.rmse_deg, 2.0 * nominal().hip.rmse_deg + 2.0);
  EXPECT_LT(s.knee.rmse_deg, 2.0 * nominal().knee.rmse_deg + 2.0);
}
// The concurrent figures (output at t against the leg at t) are where a pace change shows: the clock-timed
// whole-cycle output runs at the last cycle's pace through the cycle in which the pace changed, the
// phase-locked output follows the arm's new pace within the cycle.
TEST_P(PaceChange, PhaseLockedOutputKeepsTimeWithTheLegWhereTheClockDoesNot) {
  const Trial t = change_pace(held_out(), 3.0, GetParam());
  // The whole-cycle curve played by the clock, whichever way calibration chose for the model (phase, on
  // these trials: docs/METHOD.md §10).
  Model by_clock = *model_on_normal_1_to_7();
  by_clock.whole_cycle_play.by_phase = false;
  const Summary clock = score(t, MapperMode::kWholeCycle, std::make_shared<const Model>(by_clock));
  const Summary locked = score(t, MapperMode::kWholeCyclePhase);
  ASSERT_GE(locked.phase_concurrent_pct.count, 3u);
  EXPECT_LT(locked.hip_concurrent.rmse_deg, 0.75 * clock.hip_concurrent.rmse_deg);
  EXPECT_LT(locked.knee_concurrent.rmse_deg, 0.75 * clock.knee_concurrent.rmse_deg);
  // Knee-peak timing, which no peak time resolves below one frame of the source (Bandai's 30 Hz, about 33
  // frames per stride at any pace, as the warp stretches the frames too: 3 % of the stride). Where the
  // clock's error is well above that, the lock halves it (30 % slower: 1.94 % against 8.63 %, measured);
  // where it is within two frames, the lock is no worse by more than one (30 % faster: 3.10 % both).
  const double one_frame_pct = 100.0 / 33.0;
  const double clock_pct = clock.phase_concurrent_pct.mean_abs;
  const double locked_pct = locked.phase_concurrent_pct.mean_abs;
  if (clock_pct > 2.0 * one_frame_pct) {
    EXPECT_LT(locked_pct, 0.5 * clock_pct);
  } else {
    EXPECT_LE(locked_pct, clock_pct + one_frame_pct);
  }
  // ... and stays close to its own accuracy without the pace change.
  const Summary steady = score(held_out(), MapperMode::kWholeCyclePhase);
  EXPECT_LT(locked.hip_concurrent.rmse_deg, 1.5 * steady.hip_concurrent.rmse_deg + 1.0);
  EXPECT_LT(locked.knee_concurrent.rmse_deg, 1.5 * steady.knee_concurrent.rmse_deg + 1.0);
}
INSTANTIATE_TEST_SUITE_P(Speeds, PaceChange, ::testing::Values(0.7, 1.3), [](const auto& p) {
  return p.param < 1.0 ? std::string("Slower30pct") : std::string("Faster30pct");
});

class ArmAmplitude : public ::testing::TestWithParam<double> {};

TEST_P(ArmAmplitude, ErrorStaysBoundedOrTheCyclesAreFlagged) {
  const Summary s = score(scale_arm(held_out(), GetParam()));
  const bool flagged = s.out_of_calibration > 0;
  if (!flagged) {
    EXPECT_LT(s.hip.rmse_deg, 2.0 * nominal().hip.rmse_deg + 2.0);
    EXPECT_LT(s.knee.rmse_deg, 2.0 * nominal().knee.rmse_deg + 2.0);
  }
  // Whatever it does, it never plays extremes far outside what calibration saw.
  EXPECT_LT(std::abs(s.hip.mean_deg), 10.0);
  EXPECT_LT(std::abs(s.knee.mean_deg), 10.0);
}
// Amplitude adaptation (amplitude.adapt_cycles): learning the arm's scale from the session's first cycles
// brings a half or one-and-a-half arm swing closer to what calibration saw, so the error does not grow.
TEST_P(ArmAmplitude, AdaptationFromTheFirstCyclesDoesNotMakeItWorse) {
  const Trial t = scale_arm(held_out(), GetParam());
  Model adapted = *model_on_normal_1_to_7();
  adapted.params.amplitude.adapt_cycles = 3;
  const auto model = std::make_shared<const Model>(adapted);
  Scorer scorer;
  const TrialRun run = run_online(model, MethodParams{}.mode, t);
  scorer.add(*model, t, run);
  const Summary with = scorer.summary();
  const Summary without = score(t);
  // Within 1 %: at 1.5 x the swing the hip is 1.808 deg with adaptation against 1.802 without (measured).
  EXPECT_LE(with.knee.rmse_deg, 1.01 * without.knee.rmse_deg);
  EXPECT_LE(with.hip.rmse_deg, 1.01 * without.hip.rmse_deg);
}
INSTANTIATE_TEST_SUITE_P(Factors, ArmAmplitude, ::testing::Values(0.5, 1.5), [](const auto& p) {
  return p.param < 1.0 ? std::string("Half") : std::string("OneAndAHalf");
});

TEST(Robustness, TwoArmSwingsPerStrideAreFlaggedNotMapped) {
  Trial t = held_out();
  // From 3 s to 6 s the arm swings at twice the stride frequency.
  const Trial src = t;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double time = t.time_s[i];
    if (time < 3.0 || time > 6.0) continue;
    for (Channel c : {Channel::kShoulder, Channel::kElbow})
      t.angle(c)[i] = interpolate(src.angle(c), src.rate_hz, 3.0 + 2.0 * (time - 3.0));
  }
  const auto model = model_on_normal_1_to_7();
  const TrialRun run = run_online(model, MethodParams{}.mode, t);
  int in_segment = 0, flagged_or_rejected = 0;
  for (const CycleSpan& c : run.closed) {
    if (c.t_begin < 3.0 || c.t_end > 6.2) continue;
    ++in_segment;
    bool flagged = c.reject != CycleReject::kNone;
    for (const MappedCycle& m : run.mapped)
      if (m.span.begin == c.begin) flagged = flagged || m.restored.out_of_calibration;
    flagged_or_rejected += flagged;
  }
  EXPECT_GE(in_segment + run.rejected[static_cast<std::size_t>(CycleReject::kTooShort)], 2);
  EXPECT_EQ(flagged_or_rejected, in_segment);
  // Whatever plays meanwhile never runs the leg at the arm's doubled pace.
  for (const MappedCycle& m : run.mapped) EXPECT_GT(m.restored.period_s, 0.8 * model->mean_cycle_s);
}

TEST(Robustness, ArmHeldStillHoldsTheLeg) {
  Trial t = held_out();
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t.time_s[i] < 3.0) continue;
    t.angle(Channel::kShoulder)[i] = t.angle(Channel::kShoulder)[300];
    t.angle(Channel::kElbow)[i] = t.angle(Channel::kElbow)[300];
  }
  const auto model = model_on_normal_1_to_7();
  const TrialRun run = run_online(model, MethodParams{}.mode, t);
  const double hold_from = 3.0 + model->params.segmentation.max_cycle_s + 0.01;
  int held = 0;
  for (const LegSetpoint& sp : run.setpoints) {
    if (sp.t < hold_from) continue;
    EXPECT_FALSE(sp.valid) << "t = " << sp.t;
    held += sp.status == MapperStatus::kHoldNoArmCycle;
  }
  EXPECT_GT(held, 100);
}

}  // namespace
}  // namespace rehab
