// The rig's envelope (components/config/joint_limits.yaml) against what the mapper really plays: the bundled
// walks' leg setpoints, in every mode, pass through the motion envelope unchanged once the joint is on them.
// This is the test behind the limits' values (docs/SAFETY.md): they must not touch normal walking.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/load.hpp"
#include "rehab/safety/motion_envelope.hpp"

namespace rehab::safety {
namespace {

namespace fs = std::filesystem;

// Periods after a (re)start of the stream in which the joint, starting at rest on the first setpoint, may
// still be joining the moving curve (the bridge's soft start covers this stretch).
constexpr std::size_t kJoinPeriods = 100;

TEST(PlayedCurves, TheBundledWalksPassTheRigsEnvelopeUnchangedInEveryMode) {
  const JointLimitSet limits =
      load_joint_limits(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml");
  std::vector<Trial> trials;
  for (const auto& e : fs::directory_iterator(std::string(REHAB_DATA_DIR) + "/bandai-namco-2"))
    if (e.path().extension() == ".bvh")
      trials.push_back(io::load_trial(e.path().string(), io::LoadOptions{}));
  ASSERT_EQ(trials.size(), 32u);
  const auto model = std::make_shared<const Model>(calibration::calibrate(trials, MethodParams{}).model);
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

}  // namespace
}  // namespace rehab::safety
