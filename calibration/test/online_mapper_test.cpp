// The online mapper against the batch computation, and the arm-only segmentation against the foot-strike
// events recorded in the bundled real trials.
#include "rehab/core/online_mapper.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/cycles.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/core/hand_over.hpp"
#include "rehab/core/restoration.hpp"
#include "rehab/core/whole_cycle.hpp"
#include "rehab/io/load.hpp"

namespace rehab {
namespace {

std::string bandai(int i) {
  return std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_00" + std::to_string(i) +
         ".bvh";
}

std::shared_ptr<const Model> model_on_normal_1_to_7() {
  static const auto model = [] {
    std::vector<Trial> trials;
    for (int i = 1; i <= 7; ++i) trials.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
    return std::make_shared<const Model>(calibration::calibrate(trials, MethodParams{}).model);
  }();
  return model;
}

// The same calibration with the choice of play on (phase.choose_play = 1, off by default).
std::shared_ptr<const Model> model_on_normal_1_to_7_choosing_play() {
  static const auto model = [] {
    std::vector<Trial> trials;
    for (int i = 1; i <= 7; ++i) trials.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
    MethodParams params;
    params.phase.choose_play = 1;
    return std::make_shared<const Model>(calibration::calibrate(trials, params).model);
  }();
  return model;
}

ArmCycle arm_cycle(const CycleRecord& c) {
  return ArmCycle{c.arm.value, c.span.duration(), c.shoulder_curve, c.elbow_curve};
}

class OnlineEqualsBatch : public ::testing::TestWithParam<MapperMode> {};

TEST_P(OnlineEqualsBatch, SameCyclesSameCurvesSameSetpoints) {
  const MapperMode mode = GetParam();
  const auto model = model_on_normal_1_to_7();
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});  // not used for calibration

  // Batch: segment the whole trial at once, then restore every accepted cycle.
  std::vector<CycleRecord> batch;
  for (auto& c : extract_cycles(trial, model->params, model->rate_bounds, /*with_leg=*/false))
    if (c.span.reject == CycleReject::kNone) batch.push_back(std::move(c));
  ASSERT_GE(batch.size(), 5u);

  const TrialRun online = run_online(model, mode, trial);
  ASSERT_EQ(online.mapped.size(), batch.size());
  for (std::size_t k = 0; k < batch.size(); ++k) {
    const MappedCycle& m = online.mapped[k];
    EXPECT_EQ(m.span.begin, batch[k].span.begin);
    EXPECT_EQ(m.span.end, batch[k].span.end);
    EXPECT_EQ(m.arm.value, batch[k].arm.value);
    const RestoredCycle r = restore(*model, mode, arm_cycle(batch[k]));
    EXPECT_EQ(m.restored.curve.hip.coefficients(), r.curve.hip.coefficients());
    EXPECT_EQ(m.restored.curve.knee.coefficients(), r.curve.knee.coefficients());
    EXPECT_EQ(m.restored.period_s, r.period_s);
  }
  // Setpoint at sample i plays the latest cycle closed at or before i, from that cycle's end.
  std::size_t next = 0;
  const RestoredCycle* playing = nullptr;
  double start = 0.0;
  std::vector<RestoredCycle> restored;
  for (const auto& c : batch) restored.push_back(restore(*model, mode, arm_cycle(c)));
  // whole-cycle-phase plays at the arm's phase: the same lock run over the batch boundaries (every closed
  // cycle resyncs it, an accepted one also renormalises it).
  std::vector<double> arm_phase;
  const auto all = extract_cycles(trial, model->params, model->rate_bounds, false);
  {
    const auto masks = usable_masks(trial, model->rate_bounds, model->params.rate_filter);
    ArmPhaseLock lock = make_phase_lock(*model);
    std::size_t c = 0;
    for (std::size_t i = 0; i < trial.size(); ++i) {
      lock.push(trial.time_s[i], trial.angle(Channel::kShoulder)[i], masks[0][i] != 0);
      for (; c < all.size() && all[c].span.end == i; ++c) {
        if (all[c].span.reject == CycleReject::kNone)
          lock.resync(all[c].arm.value[0], all[c].arm.value[1], all[c].span.duration());
        else
          lock.resync();
      }
      arm_phase.push_back(lock.phase());
    }
  }
  // Hand-overs (docs/METHOD.md §10): the batch curve blended from the previous batch curve played on (its
  // phase at the sample before, advancing at its own rate), or, after a hold, from the last value played.
  const double tau = model->params.blend.hand_over_s;
  ASSERT_GT(tau, 0.0);
  const RestoredCycle* before = nullptr;
  double blend_t0 = -1e9, old_phase = 0.0, old_t = 0.0, held_hip = 0.0, held_knee = 0.0;
  bool from_curve = false, last_valid = false, any_valid = false, blending = false;
  int valid = 0, hand_overs = 0, resumes = 0;
  for (std::size_t i = 0; i < trial.size(); ++i) {
    const double t = trial.time_s[i];
    bool new_curve = false;
    // whole-cycle-phase: a rejected cycle closing resyncs the phase: the same curve hands over to itself.
    if (plays_by_phase(*model, mode) && playing)
      for (const auto& c : all)
        if (c.span.end == i && c.span.reject != CycleReject::kNone) {
          before = playing;
          new_curve = true;
        }
    while (next < batch.size() && batch[next].span.end <= i) {
      before = playing;
      playing = &restored[next];
      start = batch[next].span.t_end;
      ++next;
      new_curve = true;
    }
    const LegSetpoint& sp = online.setpoints[i];
    const bool expect_valid = playing && t - start <= model->params.segmentation.max_cycle_s;
    ASSERT_EQ(sp.valid, expect_valid) << "sample " << i;
    if (!expect_valid) {
      last_valid = false;
      blending = false;
      continue;
    }
    ++valid;
    const double phase = plays_by_phase(*model, mode) ? arm_phase[i] : (t - start) / playing->period_s;
    EXPECT_DOUBLE_EQ(sp.phase, phase) << "sample " << i;
    if ((new_curve || !last_valid) && any_valid) {
      ASSERT_FALSE(blending) << "sample " << i << ": hand-overs closer than tau";
      blending = true;
      blend_t0 = t;
      from_curve = last_valid;
      hand_overs += from_curve;
      resumes += !from_curve;
      old_phase = online.setpoints[i - 1].phase;
      old_t = trial.time_s[i - 1];
      ASSERT_TRUE(!from_curve || before);
    }
    if (blending && t - blend_t0 >= tau) blending = false;
    double hip = playing->curve.hip.evaluate(phase), knee = playing->curve.knee.evaluate(phase);
    if (blending) {
      const double p = old_phase + (t - old_t) / (from_curve ? before->period_s : 1.0);
      hip = hand_over_blend(hip, from_curve ? before->curve.hip.evaluate(p) : held_hip, t, blend_t0, tau);
      knee = hand_over_blend(knee, from_curve ? before->curve.knee.evaluate(p) : held_knee, t, blend_t0, tau);
    }
    EXPECT_NEAR(sp.hip_deg, hip, 1e-9) << "sample " << i;
    EXPECT_NEAR(sp.knee_deg, knee, 1e-9) << "sample " << i;
    held_hip = sp.hip_deg;
    held_knee = sp.knee_deg;
    last_valid = any_valid = true;
  }
  EXPECT_GT(valid, static_cast<int>(trial.size()) / 2);
  EXPECT_GE(hand_overs, static_cast<int>(batch.size()) - 2);
  std::cout << to_string(mode) << ": " << hand_overs << " hand-overs, " << resumes
            << " resumes after a hold\n";
}

INSTANTIATE_TEST_SUITE_P(Modes, OnlineEqualsBatch, ::testing::ValuesIn(all_mapper_modes()),
                         [](const auto& param_info) {
                           std::string name(to_string(param_info.param));
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

// Calibration chooses the whole-cycle mode's play by the played error of held-out trials (5 folds by trial
// on these 7), and the phase play's max_speed and follow_s on a grid, and the mapper plays it that way; with
// phase.choose_play = 0 there is no choice: the clock, and the requested bounds.
TEST(PhasePlay, CalibrationChoosesClockOrPhaseByTheHeldOutPlayedError) {
  const auto model = model_on_normal_1_to_7_choosing_play();
  const WholeCyclePlay& play = model->whole_cycle_play;
  EXPECT_EQ(play.folds, 5);
  ASSERT_TRUE(std::isfinite(play.cv_clock_deg) && std::isfinite(play.cv_phase_deg));
  EXPECT_GT(play.cv_clock_deg, 0.0);
  EXPECT_EQ(play.by_phase, play.cv_phase_deg < play.cv_clock_deg);
  EXPECT_EQ(plays_by_phase(*model, MapperMode::kWholeCycle), play.by_phase);
  EXPECT_TRUE(plays_by_phase(*model, MapperMode::kWholeCyclePhase));
  EXPECT_FALSE(plays_by_phase(*model, MapperMode::kBaseline));
  // The phase play's bounds come from the same folds' fixed grid.
  EXPECT_TRUE(model->params.phase.max_speed == 1.5 || model->params.phase.max_speed == 2.0);
  const double follow = model->params.phase.follow_s;
  EXPECT_TRUE(follow == 0.05 || follow == 0.1 || follow == 0.2) << follow;
  std::cout << "clock " << play.cv_clock_deg << " deg, phase " << play.cv_phase_deg
            << " deg: " << (play.by_phase ? "phase" : "clock") << "\n";

  std::vector<Trial> trials;
  for (int i = 1; i <= 3; ++i) trials.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
  const MethodParams none;  // the default: no choice
  ASSERT_EQ(none.phase.choose_play, 0);
  const Model without = calibration::calibrate(trials, none).model;
  EXPECT_EQ(without.whole_cycle_play.folds, 0);
  EXPECT_EQ(without.params.phase.max_speed, none.phase.max_speed);
  EXPECT_EQ(without.params.phase.follow_s, none.phase.follow_s);
  EXPECT_FALSE(plays_by_phase(without, MapperMode::kWholeCycle));
}

// Played by phase, a held-out trial with planted rate-gate rejections (short shoulder spikes, as a marker
// swap makes) stays within the envelope's per-sample limits (4 deg hip, 7 deg knee at 100 Hz,
// docs/SAFETY.md) at every sample, cycle boundaries included: before session 5 the phase held through the
// rejected samples and jumped by up to max_speed x the gap at the next usable one (15.5 / 25.8 deg on the
// Bandai leave-one-trial-out, docs/ACCURACY.md).
TEST(PhasePlay, NoStepAboveTheEnvelopeAtBoundariesOrAfterRejectedSamples) {
  const auto model = model_on_normal_1_to_7();
  Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  auto& shoulder = trial.angle(Channel::kShoulder);
  int planted = 0;
  for (std::size_t start = 150; start + 6 < trial.size(); start += 97, ++planted)  // every ~1 s, off-beat
    for (std::size_t i = start; i < start + 5; ++i) shoulder[i] += 120.0;
  ASSERT_GE(planted, 5);
  for (const double follow : {0.1, 0.0}) {  // the smooth rate, and the former play (its gaps fixed too)
    Model m = *model;
    m.params.phase.follow_s = follow;
    const auto with = std::make_shared<const Model>(m);
    const TrialRun run = run_online(with, MapperMode::kWholeCyclePhase, trial);
    ASSERT_GE(run.mapped.size(), 5u);
    std::size_t boundaries = 0;
    for (const auto& c : run.closed) boundaries += c.reject == CycleReject::kNone ? 1 : 0;
    EXPECT_GE(boundaries, 5u);
    double hip = 0.0, knee = 0.0;
    const LegSetpoint* before = nullptr;
    for (const LegSetpoint& sp : run.setpoints) {
      if (!sp.valid) continue;
      if (before) {
        hip = std::max(hip, std::abs(sp.hip_deg - before->hip_deg));
        knee = std::max(knee, std::abs(sp.knee_deg - before->knee_deg));
      }
      before = &sp;
    }
    std::cout << "follow_s " << follow << ": largest step hip " << hip << ", knee " << knee << " deg\n";
    EXPECT_LE(hip, 4.0) << "follow_s " << follow;
    EXPECT_LE(knee, 7.0) << "follow_s " << follow;
  }
}

// The default whole-cycle model keeps its calibration cycles, and an arm it never saw plays the nearest
// ones' curve; asked to, it plays the mean curve. (Whether it also blends them into ordinary cycles is its
// cross-validation's choice: on these 7 trials, with the segment-frame angles, the chosen weight is 0.)
TEST(WholeCycleFallback, AnUnusualArmPlaysItsNearestCalibrationCycles) {
  const auto model = model_on_normal_1_to_7();
  ASSERT_TRUE(model->whole_cycle.has_neighbours());
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  const auto cycles = extract_cycles(trial, model->params, model->rate_bounds, /*with_leg=*/false);
  ASSERT_FALSE(cycles.empty());
  ArmCycle unusual = arm_cycle(cycles.front());
  const double mean = unusual.shoulder_curve.mean();
  unusual.shoulder_curve = (unusual.shoulder_curve.array() - mean) * 4.0 + mean;  // 4 x the swing
  const Eigen::VectorXd u =
      whole_cycle_inputs(unusual.shoulder_curve, unusual.elbow_curve, unusual.duration_s,
                         model->whole_cycle.arm_order, model->whole_cycle.range_normalised);
  ASSERT_TRUE(model->whole_cycle.unusual(u));
  const Eigen::VectorXd near = model->whole_cycle.neighbour_prediction(u);
  const Eigen::Index half = near.size() / 2;

  const RestoredCycle r = restore(*model, MapperMode::kWholeCycle, unusual);
  EXPECT_TRUE(r.out_of_calibration);
  EXPECT_EQ(r.curve.hip.coefficients(), near.head(half));
  EXPECT_EQ(r.curve.knee.coefficients(), near.tail(half));
  EXPECT_NE(r.curve.hip.coefficients(), model->mean_curve.hip.coefficients());

  Model with_mean = *model;
  with_mean.params.whole_cycle.neighbour_fallback = 0;
  const RestoredCycle m = restore(with_mean, MapperMode::kWholeCycle, unusual);
  EXPECT_TRUE(m.out_of_calibration);
  EXPECT_EQ(m.curve.hip.coefficients(), model->mean_curve.hip.coefficients());
  EXPECT_EQ(m.curve.knee.coefficients(), model->mean_curve.knee.coefficients());
}

// The played knee peak's value error: a knee played 5 degrees higher everywhere has its peak 5 degrees
// higher in every scored cycle, at the same time; the hip's figures do not move.
TEST(Scorer, PlayedKneePeakValueAndTimeAgainstTheRealPeak) {
  const auto model = model_on_normal_1_to_7();
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  const TrialRun run = run_online(model, MapperMode::kWholeCycle, trial);
  TrialRun raised = run;
  for (LegSetpoint& sp : raised.setpoints) sp.knee_deg += 5.0;
  Scorer as_run, as_raised;
  as_run.add(*model, trial, run);
  as_raised.add(*model, trial, raised);
  const Summary a = as_run.summary(), b = as_raised.summary();
  ASSERT_GE(a.knee_peak_concurrent_deg.count, 5u);
  EXPECT_EQ(b.knee_peak_concurrent_deg.count, a.knee_peak_concurrent_deg.count);
  EXPECT_NEAR(b.knee_peak_concurrent_deg.mean, a.knee_peak_concurrent_deg.mean + 5.0, 1e-9);
  EXPECT_NEAR(b.knee_peak_concurrent_deg.std, a.knee_peak_concurrent_deg.std, 1e-9);
  EXPECT_EQ(b.phase_concurrent_pct.mean, a.phase_concurrent_pct.mean);
  EXPECT_EQ(b.hip_concurrent.rmse_deg, a.hip_concurrent.rmse_deg);
  EXPECT_NEAR(b.knee_concurrent.mean_deg, a.knee_concurrent.mean_deg + 5.0, 1e-9);
  // A played knee below the real one everywhere has a negative peak error in every cycle.
  for (LegSetpoint& sp : raised.setpoints) sp.knee_deg -= 100.0;
  Scorer lowered;
  lowered.add(*model, trial, raised);
  EXPECT_NEAR(lowered.summary().knee_peak_concurrent_deg.mean_abs,
              -lowered.summary().knee_peak_concurrent_deg.mean, 1e-9);
}

TEST(OnlineMapper, NoSetpointBeforeTheFirstCycleAndResetStartsOver) {
  const auto model = model_on_normal_1_to_7();
  OnlineMapper mapper(model, MapperMode::kPaper);
  EXPECT_FALSE(mapper.push({0.0, 10.0, 20.0}).setpoint.valid);
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  const TrialRun a = run_online(model, MapperMode::kPaper, trial);
  mapper.reset();
  for (std::size_t i = 0; i < trial.size(); ++i) {
    const MapperStep step =
        mapper.push({trial.time_s[i], trial.angle(Channel::kShoulder)[i], trial.angle(Channel::kElbow)[i]});
    ASSERT_EQ(step.setpoint.valid, a.setpoints[i].valid);
    if (step.setpoint.valid) {
      ASSERT_EQ(step.setpoint.hip_deg, a.setpoints[i].hip_deg);
    }
  }
}

// A recorded output equal to the replay scores as the replay; a changed one is counted and scores otherwise.
TEST(RecordedOutput, ScoredWithTheReplaysCyclesAndComparedBitForBit) {
  const auto model = model_on_normal_1_to_7();
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  const TrialRun replay = run_online(model, MapperMode::kPaper, trial);
  std::vector<LegSetpoint> played;
  for (const LegSetpoint& sp : replay.setpoints) {
    LegSetpoint p;  // what a recording carries: time, validity, angles
    p.t = sp.t;
    p.valid = sp.valid;
    p.hip_deg = sp.hip_deg;
    p.knee_deg = sp.knee_deg;
    played.push_back(p);
  }
  EXPECT_EQ(setpoint_differences(replay.setpoints, played), 0u);
  Scorer a, b;
  a.add(*model, trial, replay);
  b.add(*model, trial, with_played_setpoints(replay, played));
  EXPECT_EQ(a.summary().hip.rmse_deg, b.summary().hip.rmse_deg);
  EXPECT_EQ(a.summary().knee.rmse_deg, b.summary().knee.rmse_deg);
  EXPECT_EQ(a.summary().cycles_used, b.summary().cycles_used);
  std::size_t changed = 0;
  for (LegSetpoint& p : played)
    if (p.valid && changed < 50) {
      p.hip_deg += 10.0;
      ++changed;
    }
  ASSERT_EQ(changed, 50u);
  EXPECT_EQ(setpoint_differences(replay.setpoints, played), 50u);
  Scorer c;
  c.add(*model, trial, with_played_setpoints(replay, played));
  EXPECT_NE(c.summary().hip.rmse_deg, a.summary().hip.rmse_deg);
  played.pop_back();
  EXPECT_THROW(with_played_setpoints(replay, played), InputError);
}

TEST(OnlineMapper, AnElbowGapRejectsTheCycleOnlineAndInBatchAlike) {
  const auto model = model_on_normal_1_to_7();
  Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  for (std::size_t i = 400; i < 405; ++i) trial.angle(Channel::kElbow)[i] = std::nan("");
  std::vector<std::size_t> batch_begins;
  int batch_gaps = 0;
  for (const auto& c : extract_cycles(trial, model->params, model->rate_bounds, false)) {
    if (c.span.reject == CycleReject::kNone) batch_begins.push_back(c.span.begin);
    batch_gaps += c.span.reject == CycleReject::kGap;
  }
  const TrialRun online = run_online(model, MethodParams{}.mode, trial);
  std::vector<std::size_t> online_begins;
  for (const auto& m : online.mapped) online_begins.push_back(m.span.begin);
  EXPECT_EQ(online_begins, batch_begins);
  EXPECT_EQ(batch_gaps, 1);
  EXPECT_EQ(online.rejected[static_cast<std::size_t>(CycleReject::kGap)], 1);
}

// Amplitude adaptation learns, from the first N accepted cycles, the factor that brings the session's arm
// swing back to the calibration's, within its bounds; off, the scale stays 1.
TEST(OnlineMapper, AmplitudeAdaptationLearnsTheArmScaleFromTheFirstCycles) {
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  auto scaled = [&](double factor) {
    Trial t = trial;
    for (Channel c : {Channel::kShoulder, Channel::kElbow}) {
      double mean = 0.0;
      for (double x : t.angle(c)) mean += x;
      mean /= static_cast<double>(t.size());
      for (double& x : t.angle(c)) x = mean + factor * (x - mean);
    }
    return t;
  };
  auto scale_after = [&](const Trial& t, int cycles, double max_scale) {
    Model m = *model_on_normal_1_to_7();
    m.params.amplitude.adapt_cycles = cycles;
    m.params.amplitude.max_scale = max_scale;
    OnlineMapper mapper(std::make_shared<const Model>(m), MapperMode::kWholeCycle);
    for (std::size_t i = 0; i < t.size(); ++i)
      mapper.push({t.time_s[i], t.angle(Channel::kShoulder)[i], t.angle(Channel::kElbow)[i]});
    EXPECT_GE(mapper.accepted(), cycles);
    return mapper.arm_scale();
  };
  const auto nominal = scale_after(trial, 3, 2.0);
  const auto smaller = scale_after(scaled(0.8), 3, 2.0);
  for (std::size_t c = 0; c < 2; ++c) {
    ASSERT_LT(nominal[c] / 0.8, 2.0);
    EXPECT_NEAR(smaller[c], nominal[c] / 0.8, 0.05 * nominal[c]) << "channel " << c;  // 1.25 x the nominal's
  }
  const auto bounded = scale_after(scaled(0.25), 3, 1.5);
  EXPECT_EQ(bounded[0], 1.5);  // a quarter swing needs ~4x: held at the bound
  EXPECT_EQ(bounded[1], 1.5);
  const auto off = scale_after(scaled(0.5), 0, 2.0);
  EXPECT_EQ(off[0], 1.0);
  EXPECT_EQ(off[1], 1.0);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// With amplitude.adapt_offset the first N cycles also give the arm's offset: a sensor mounted 8 deg off on
// the shoulder and -5 deg on the elbow is shifted back by exactly as much, and from the Nth cycle on the
// restored leg curve is the one of the unshifted arm; without it the shift stays 0.
TEST(OnlineMapper, OffsetAdaptationRemovesTheSessionsArmOffset) {
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  Trial moved = trial;
  for (double& x : moved.angle(Channel::kShoulder)) x += 8.0;
  for (double& x : moved.angle(Channel::kElbow)) x -= 5.0;
  struct Run {
    std::array<double, 2> shift;
    std::vector<double> hip_a0;  // each mapped cycle's restored hip mean
  };
  auto run = [&](const Trial& t, int offset) {
    Model m = *model_on_normal_1_to_7();
    m.params.amplitude.adapt_cycles = 3;
    m.params.amplitude.adapt_offset = offset;
    OnlineMapper mapper(std::make_shared<const Model>(m), MapperMode::kWholeCycle);
    Run r;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const MapperStep step =
          mapper.push({t.time_s[i], t.angle(Channel::kShoulder)[i], t.angle(Channel::kElbow)[i]});
      if (step.mapped) r.hip_a0.push_back(step.mapped->restored.curve.hip.coefficients()[0]);
    }
    EXPECT_GE(mapper.accepted(), 4);
    r.shift = mapper.arm_shift();
    return r;
  };
  const Run plain = run(trial, 1), shifted = run(moved, 1), off = run(moved, 0);
  EXPECT_NEAR(shifted.shift[0], plain.shift[0] - 8.0, 1e-6);
  EXPECT_NEAR(shifted.shift[1], plain.shift[1] + 5.0, 1e-6);
  EXPECT_EQ(off.shift[0], 0.0);
  EXPECT_EQ(off.shift[1], 0.0);
  ASSERT_EQ(shifted.hip_a0.size(), plain.hip_a0.size());
  for (std::size_t c = 2; c < plain.hip_a0.size(); ++c)  // from the third (the Nth) cycle on, adapted alike
    EXPECT_NEAR(shifted.hip_a0[c], plain.hip_a0[c], 1e-6) << "cycle " << c;
}

// The rig segments cycles from the arm alone; where the lab marked the driven leg's foot strikes, the arm
// cycles must last as long as the strides.
TEST(ArmSegmentation, CycleDurationsMatchFootStrikeIntervals) {
  // Segmentation alone: the rate gate is opened wide (the filter has its own tests).
  std::array<RateBounds, kChannelCount> open_gate;
  open_gate.fill(RateBounds{-1e9, 1e9});
  const std::string dir = REHAB_DATA_DIR;
  const char* files[] = {"/btkdata-pig/PiG_Motion-FlatFoot-Full.c3d",
                         "/btkdata-pig/PiG_Motion-FlatFoot-One.c3d",
                         "/btkdata-pig/PiG_Motion-FlatFoot-Hole.c3d"};
  // The biomechzoo trials are too short (about one stride after the segmenter's warm-up) or, in the turns,
  // the arm stops swinging regularly: they have no two arm cycles to compare with their strides.
  for (const char* f : files) {
    const Trial t = io::load_trial(dir + f, io::LoadOptions{});
    ASSERT_GE(t.foot_strikes_s.size(), 3u) << f;
    std::vector<double> strides, cycles;
    for (std::size_t i = 1; i < t.foot_strikes_s.size(); ++i)
      strides.push_back(t.foot_strikes_s[i] - t.foot_strikes_s[i - 1]);
    for (const auto& c : extract_cycles(t, MethodParams{}, open_gate, false))
      if (c.span.reject == CycleReject::kNone) cycles.push_back(c.span.duration());
    ASSERT_FALSE(cycles.empty()) << f;
    EXPECT_NEAR(median(cycles), median(strides), 0.1 * median(strides)) << f;
  }
}

}  // namespace
}  // namespace rehab
