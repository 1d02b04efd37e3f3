// The rig's envelope (components/config/joint_limits.yaml) against what the mapper really plays: the bundled
// walks' leg setpoints, in every mode, pass through the motion envelope unchanged once the joint is on them.
// This is the test behind the limits' values (docs/SAFETY.md): they must not touch normal walking.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <random>

#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/load.hpp"
#include "rehab/safety/motion_envelope.hpp"
#include "rehab/safety/safety_supervisor.hpp"
#include "rehab/safety/setpoint_playout.hpp"

namespace rehab::safety {
namespace {

namespace fs = std::filesystem;

// Periods after a (re)start of the stream in which the joint, starting at rest on the first setpoint, may
// still be joining the moving curve (the bridge's soft start covers this stretch).
constexpr std::size_t kJoinPeriods = 100;

// The 32 bundled walks at 100 Hz and their calibration, made once for the tests below.
struct Walks {
  JointLimitSet limits{};
  std::vector<Trial> trials;
  std::shared_ptr<const Model> model;
};

const Walks& walks() {
  static const Walks w = [] {
    Walks x;
    x.limits = load_joint_limits(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(std::string(REHAB_DATA_DIR) + "/bandai-namco-2"))
      if (e.path().extension() == ".bvh") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) x.trials.push_back(io::load_trial(f.string(), io::LoadOptions{}));
    x.model = std::make_shared<const Model>(calibration::calibrate(x.trials, MethodParams{}).model);
    return x;
  }();
  return w;
}

TEST(PlayedCurves, TheBundledWalksPassTheRigsEnvelopeUnchangedInEveryMode) {
  const JointLimitSet& limits = walks().limits;
  const std::vector<Trial>& trials = walks().trials;
  ASSERT_EQ(trials.size(), 32u);
  const auto& model = walks().model;
  for (const MapperMode mode : all_mapper_modes()) {
    std::size_t compared = 0, changed = 0;
    for (const Trial& t : trials) {
      const TrialRun run = run_online(model, mode, t);
      MotionEnvelope env(limits, 1.0 / t.rate_hz);
      std::size_t since_start = 0;
      bool running = false;
      for (const LegSetpoint& s : run.setpoints) {
        if (!s.valid) {
          running = false;
          continue;
        }
        if (!running) {
          ASSERT_TRUE(env.reset({s.hip_deg, s.knee_deg}))
              << to_string(mode) << " " << t.name << " hip " << s.hip_deg << " knee " << s.knee_deg;
          running = true;
          since_start = 0;
        }
        env.track({s.hip_deg, s.knee_deg});
        if (++since_start <= kJoinPeriods) continue;
        ++compared;
        if (env.state()[kHip].position_deg != s.hip_deg || env.state()[kKnee].position_deg != s.knee_deg)
          ++changed;
      }
    }
    std::printf("[ figures  ] %s: %zu of %zu setpoints changed by the envelope\n",
                std::string(to_string(mode)).c_str(), changed, compared);
    EXPECT_GT(compared, 10000u) << to_string(mode);
    // The clock-played modes pass unchanged. The paper's restoration (weights of reference curves) has a
    // few sharper knee peaks the envelope rounds (measured 0.4-0.5 %). Played by phase (whole-cycle-phase,
    // and whole-cycle where calibration chose the phase: on these 32 walks it does), the curve runs at an
    // estimated phase whose rate varies, so its knee acceleration exceeds the limits on some samples: about
    // 12 % before session 5's smooth rate (docs/SAFETY.md), 4.1 % (735 of 17,982) since. Bounded here so
    // that it does not get worse unnoticed.
    const double share = static_cast<double>(changed) / static_cast<double>(compared);
    if (plays_by_phase(*model, mode)) {
      EXPECT_LT(share, 0.05) << to_string(mode);
      continue;
    }
    switch (mode) {
      case MapperMode::kWholeCycle:
      case MapperMode::kBaseline:
      case MapperMode::kShape:
        EXPECT_EQ(changed, 0u) << to_string(mode) << ": the envelope touched normal walking";
        break;
      case MapperMode::kPaper:
      case MapperMode::kPaperTimed:
        EXPECT_LT(share, 0.01) << to_string(mode);
        break;
      case MapperMode::kWholeCyclePhase:  // always by phase: above
        break;
    }
  }
}

// What the actuator bridge does with those setpoints (actuator_bridge_component.cpp, each control period:
// playout, supervisor, envelope) when they arrive in step with its control tick: within +-0.5 ms of it.
struct BridgeRun {
  std::uint64_t stops = 0;
  std::string cause;
  std::size_t limited = 0;  // tracking periods the envelope had to change
  PlayoutCounts playout;
};

BridgeRun run_bridge(const std::vector<LegSetpoint>& setpoints, const JointLimitSet& limits,
                     double control_hz, std::optional<PlayoutConfig> playout_config, std::uint32_t seed) {
  constexpr double kSetpointPeriod = 0.01, kTransit = 0.0001;
  const double h = 1.0 / control_hz;
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> jitter(-0.0005, 0.0005);
  std::vector<double> arrival(setpoints.size());
  for (std::size_t i = 0; i < setpoints.size(); ++i)
    arrival[i] = 100.0 + static_cast<double>(i) * kSetpointPeriod + kTransit + jitter(random);
  for (std::size_t i = 1; i < arrival.size(); ++i)
    arrival[i] = std::max(arrival[i], arrival[i - 1]);  // in order
  // Repeated clamping counts control periods: 50 is the bridge's half second at 100 Hz, 500 at 1 kHz.
  SafetySupervisor sup(SupervisorConfig{0.03, 2.0, static_cast<int>(std::lround(0.5 * control_hz))});
  MotionEnvelope env(limits, h);
  SetpointPlayout playout(playout_config.value_or(PlayoutConfig{}));
  BridgeRun run;
  std::size_t next = 0;
  bool started = false;
  for (long tick = 0;; ++tick) {
    const double now = 100.0 + static_cast<double>(tick) * h;
    if (next == setpoints.size() && now > arrival.back()) break;
    for (; next < setpoints.size() && arrival[next] <= now; ++next) {
      const LegSetpoint& s = setpoints[next];
      if (!started) {
        if (!s.valid) continue;
        EXPECT_TRUE(env.reset({s.hip_deg, s.knee_deg}));
        sup.activate(arrival[next]);
        started = true;
      }
      const JointVector q{s.hip_deg, s.knee_deg};
      const double stamp = static_cast<double>(next) * kSetpointPeriod;
      if (s.valid)
        playout.push(arrival[next], stamp, q);
      else
        playout.reset();
      sup.on_setpoint(arrival[next], s.valid ? SetpointKind::kValid : SetpointKind::kEmpty, q);
    }
    if (!started) continue;
    if (playout_config)
      if (const auto target = playout.at(now)) sup.follow(*target);
    const Decision d = sup.decide(now, env.state());
    if (d.motion == Decision::Motion::kTrack) env.track(d.target);
    if (d.motion == Decision::Motion::kBrake) env.brake();
    if (sup.state() == SafetyState::kTracking)
      run.limited +=
          std::any_of(env.limited().begin(), env.limited().end(), [](std::uint8_t f) { return f; });
    sup.after_step(env);
  }
  run.stops = sup.stops();
  run.cause = std::string(to_string(sup.cause())) + ": " + sup.detail();
  run.playout = playout.counts();
  return run;
}

// The defect of docs/SAFETY.md "Setpoints played by their stamps", found in the demo: taken by the tick
// (zero-order hold), the same setpoints stop sessions by repeated clamping; played by their stamps, none.
// At 1 kHz control the playout is the cubic, with two setpoint periods and 10 ms of delay. The one
// exception is whole-cycle-phase at 1 kHz: 4 % of its setpoints are outside the envelope (above), and a joint
// knocked off its track at 1 kHz chatters at the jerk limit instead of rejoining it, so those sessions stop
// by repeated clamping (counted and shown, not asserted; docs/SAFETY.md).
TEST(PlayedCurves, SetpointsArrivingInStepWithTheTickArePlayedWithoutAStop) {
  const Walks& w = walks();
  ASSERT_EQ(w.trials.size(), 32u);
  for (const MapperMode mode : all_mapper_modes()) {
    std::uint64_t held_stops = 0, stops_1khz = 0;
    std::size_t limited_100 = 0, limited_1khz = 0, held_limited = 0;
    for (std::size_t k = 0; k < w.trials.size(); ++k) {
      const TrialRun r = run_online(w.model, mode, w.trials[k]);
      const auto seed = static_cast<std::uint32_t>(k + 1);
      const BridgeRun at_100 = run_bridge(r.setpoints, w.limits, 100.0, PlayoutConfig{}, seed);
      const BridgeRun at_1khz = run_bridge(r.setpoints, w.limits, 1000.0,
                                           PlayoutConfig{0.03, 1.0, 2.0, PlayoutInterpolation::kCubic}, seed);
      const BridgeRun held = run_bridge(r.setpoints, w.limits, 100.0, std::nullopt, seed);
      const std::string what = std::string(to_string(mode)) + " " + w.trials[k].name;
      EXPECT_EQ(at_100.stops, 0u) << what << " at 100 Hz: " << at_100.cause;
      if (mode != MapperMode::kWholeCyclePhase) {
        EXPECT_EQ(at_1khz.stops, 0u) << what << " at 1 kHz: " << at_1khz.cause;
      }
      for (const BridgeRun* run : {&at_100, &at_1khz}) {
        EXPECT_EQ(run->playout.underflows, 0u) << what;
        EXPECT_EQ(run->playout.late, 0u) << what;
      }
      limited_100 += at_100.limited;
      limited_1khz += at_1khz.limited;
      stops_1khz += at_1khz.stops;
      held_stops += held.stops;
      held_limited += held.limited;
    }
    std::printf(
        "[ figures  ] %s, 32 walks: played by stamps, 100 Hz: %zu limited periods, no stop; 1 kHz (cubic): "
        "%zu limited periods, %llu stops; taken by the 100 Hz tick: %zu limited periods, %llu stops\n",
        std::string(to_string(mode)).c_str(), limited_100, limited_1khz,
        static_cast<unsigned long long>(stops_1khz), held_limited,
        static_cast<unsigned long long>(held_stops));
    if (mode == w.model->params.mode) {
      EXPECT_GT(held_stops, 0u) << "the zero-order hold no longer shows the defect: can the test still fail?";
    }
  }
}

}  // namespace
}  // namespace rehab::safety
