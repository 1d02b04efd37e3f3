// CommonCycles: several runs of one trial scored on the cycles every one of them played whole, so the
// figures of `rehab report --compare` (each model, each baseline, each pair) are over the same cycles.
#include "paired_scores.hpp"

#include <gtest/gtest.h>

#include "../../../core/test/synthetic.hpp"
#include "rehab/calibration/calibrate.hpp"

namespace rehab::cli {
namespace {

Trial walk(unsigned seed) {
  test::SyntheticGait g;
  g.seed = seed;
  g.noise_deg = 0.3;  // the elbow's extremes vary a little: the linear map has all its rank
  for (int c = 0; c < 10; ++c) {
    g.periods_s.push_back(1.0 + 0.02 * (c % 3));
    g.shoulder_amp_per_cycle.push_back(15.0 + (c * 5) % 9);
  }
  return test::make_trial(g);
}

TEST(CommonCycles, KeepsOnlyTheCyclesEveryRunPlayedWhole) {
  const Trial trial = walk(3);
  const auto model =
      std::make_shared<const Model>(calibration::calibrate({walk(1), walk(2)}, MethodParams{}).model);
  const TrialRun a = run_online(model, MapperMode::kWholeCycle, trial);
  const TrialRun base = run_online(model, MapperMode::kBaseline, trial);
  const std::vector<PlayedCycle> played = played_cycles(trial, a);
  ASSERT_GE(played.size(), 5u);
  // A third run that held one sample in its third played cycle: that cycle is no longer common.
  TrialRun held = a;
  const PlayedCycle dropped = played[2];
  held.setpoints[dropped.begin + dropped.samples / 2].valid = false;

  const CommonCycles all(trial, {&a, &base});
  EXPECT_EQ(all.size(), paired_cycles(trial, a, base).size());
  const CommonCycles common(trial, {&a, &base, &held});
  EXPECT_EQ(common.size(), all.size() - 1);
  const std::vector<PairedCycle> kept = common.paired(a, base);
  EXPECT_EQ(kept.size(), common.size());
  for (const PairedCycle& c : kept) EXPECT_NE(c.a.begin, dropped.begin);
  // The kept cycles are scored as paired_cycles scores them.
  const std::vector<PairedCycle> full = paired_cycles(trial, a, base);
  std::size_t j = 0;
  for (const PairedCycle& c : full) {
    if (c.a.begin == dropped.begin) continue;
    ASSERT_LT(j, kept.size());
    EXPECT_EQ(kept[j].a.begin, c.a.begin);
    EXPECT_DOUBLE_EQ(kept[j].a.hip_rmse_deg, c.a.hip_rmse_deg);
    EXPECT_DOUBLE_EQ(kept[j].b.knee_rmse_deg, c.b.knee_rmse_deg);
    ++j;
  }
  // PairedScores over them counts exactly those cycles.
  PairedScores scores;
  scores.add(0, "walk", kept);
  EXPECT_EQ(scores.pooled().cycles, kept.size());
  EXPECT_TRUE(CommonCycles(trial, {}).size() == 0);
}

}  // namespace
}  // namespace rehab::cli
