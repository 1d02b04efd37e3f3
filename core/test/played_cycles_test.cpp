#include "rehab/core/played_cycles.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace rehab {
namespace {

// A trial whose real hip and knee are 10 and 20 deg everywhere, and a run with two closed cycles.
struct Fixture {
  Trial trial;
  TrialRun run;
  Fixture() {
    trial.rate_hz = 100.0;
    for (int i = 0; i < 30; ++i) {
      trial.time_s.push_back(i / 100.0);
      trial.angle(Channel::kShoulder).push_back(0.0);
      trial.angle(Channel::kElbow).push_back(0.0);
      trial.angle(Channel::kHip).push_back(10.0);
      trial.angle(Channel::kKnee).push_back(20.0);
      LegSetpoint sp;
      sp.t = i / 100.0;
      sp.valid = true;
      sp.hip_deg = i < 10 ? 13.0 : 10.0 + (i % 2 == 0 ? 1.0 : -1.0);  // errors: 3 in cycle 1, +-1 in cycle 2
      sp.knee_deg = 20.0;
      run.setpoints.push_back(sp);
    }
    run.closed.push_back({0, 10, 0.0, 0.1, CycleReject::kNone});
    run.closed.push_back({10, 30, 0.1, 0.3, CycleReject::kTooLong});  // rejected cycles are played too
  }
};

TEST(PlayedCycles, RmseOfEveryClosedCycleAtTheSameTime) {
  const Fixture f;
  const std::vector<PlayedCycle> c = played_cycles(f.trial, f.run);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].begin, 0u);
  EXPECT_EQ(c[0].samples, 10u);
  EXPECT_DOUBLE_EQ(c[0].hip_rmse_deg, 3.0);
  EXPECT_DOUBLE_EQ(c[0].knee_rmse_deg, 0.0);
  EXPECT_DOUBLE_EQ(c[1].hip_rmse_deg, 1.0);
  EXPECT_NEAR(c[1].duration_s, 0.2, 1e-12);
}

TEST(PlayedCycles, ACycleWithAHoldOrAMissingLegSampleIsLeftOut) {
  Fixture f;
  f.run.setpoints[3].valid = false;
  f.trial.angle(Channel::kKnee)[25] = std::nan("");
  EXPECT_TRUE(played_cycles(f.trial, f.run).empty());
}

// Two runs that closed different cycles (two models segment the arm differently): only the cycles both
// played whole over the same samples are paired, each with its own run's error.
TEST(PairedCycles, PairsOnlyTheSameCyclesPlayedWholeByBothRuns) {
  const Fixture f;
  TrialRun other = f.run;
  for (LegSetpoint& sp : other.setpoints) sp.hip_deg = 12.0;  // 2 deg off everywhere
  other.closed = {{0, 10, 0.0, 0.1, CycleReject::kNone},
                  {10, 20, 0.1, 0.2, CycleReject::kNone},
                  {20, 30, 0.2, 0.3, CycleReject::kNone}};
  std::vector<PairedCycle> p = paired_cycles(f.trial, f.run, other);
  ASSERT_EQ(p.size(), 1u);  // [10, 30) of the first run is neither [10, 20) nor [20, 30)
  EXPECT_EQ(p[0].a.begin, 0u);
  EXPECT_DOUBLE_EQ(p[0].a.hip_rmse_deg, 3.0);
  EXPECT_DOUBLE_EQ(p[0].b.hip_rmse_deg, 2.0);
  other.closed[1].end = 30;
  p = paired_cycles(f.trial, f.run, other);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[1].b.begin, 10u);
  EXPECT_DOUBLE_EQ(p[1].a.hip_rmse_deg, 1.0);
  EXPECT_DOUBLE_EQ(p[1].b.hip_rmse_deg, 2.0);
  other.setpoints[12].valid = false;  // a hold in the other run's second cycle: that pair goes
  EXPECT_EQ(paired_cycles(f.trial, f.run, other).size(), 1u);
}

}  // namespace
}  // namespace rehab
