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

}  // namespace
}  // namespace rehab
