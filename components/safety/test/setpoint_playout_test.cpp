// The setpoint playout (jitter buffer), each rule with numbers worked out by hand, and the defect it exists
// for: setpoints arriving in step with the control tick (docs/SAFETY.md "Setpoints played by their stamps").
#include "rehab/safety/setpoint_playout.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rehab/core/error.hpp"

namespace rehab::safety {
namespace {

constexpr double kTol = 1e-9;

void expect_target(const std::optional<JointVector>& got, const JointVector& want) {
  ASSERT_TRUE(got.has_value());
  EXPECT_NEAR((*got)[0], want[0], kTol);
  EXPECT_NEAR((*got)[1], want[1], kTol);
}

TEST(SetpointPlayout, NothingBeforeTheFirstSetpoint) {
  SetpointPlayout p(PlayoutConfig{0.02, 1.0});
  EXPECT_FALSE(p.at(100.0).has_value());
  EXPECT_TRUE(p.empty());
}

TEST(SetpointPlayout, InterpolatesAtTheDelayBehindTheFastestTransit) {
  SetpointPlayout p(PlayoutConfig{0.02, 1.0});
  // Transits (arrival - stamp): 95.001, 95.001, 95.003: the third came 2 ms slower than the others.
  p.push(100.001, 5.00, {0.0, 0.0});
  p.push(100.011, 5.01, {10.0, 20.0});
  p.push(100.023, 5.02, {20.0, 40.0});
  EXPECT_NEAR(p.fastest_transit_s(), 95.001, kTol);
  // Stamp time 100.036 - 95.001 - 0.020 = 5.015: halfway from 5.01 to 5.02.
  expect_target(p.at(100.036), {15.0, 30.0});
  EXPECT_NEAR(p.last_lag_s(), 0.005, kTol);
  // 100.0385 -> 5.0175: three quarters of the way.
  expect_target(p.at(100.0385), {17.5, 35.0});
  EXPECT_EQ(p.counts().underflows, 0u);
}

TEST(SetpointPlayout, BeforeTheFirstIsDueItGivesTheFirst) {
  SetpointPlayout p(PlayoutConfig{0.02, 1.0});
  p.push(100.000, 5.0, {1.0, 2.0});
  expect_target(p.at(100.005), {1.0, 2.0});  // stamp time 4.985, before 5.0
  EXPECT_EQ(p.counts().underflows, 0u);
}

TEST(SetpointPlayout, PastTheNewestItHoldsTheNewestAndCountsAnUnderflow) {
  SetpointPlayout p(PlayoutConfig{0.02, 1.0});
  p.push(100.000, 5.00, {0.0, 0.0});
  p.push(100.010, 5.01, {10.0, 20.0});
  expect_target(p.at(100.0295), {9.5, 19.0});  // stamp time 5.0095: not yet past the newest
  EXPECT_EQ(p.counts().underflows, 0u);
  expect_target(p.at(100.040), {10.0, 20.0});  // 5.02: past it
  EXPECT_EQ(p.counts().underflows, 1u);
  // A setpoint stamped before the time already played is late: counted, then interpolated from.
  p.push(100.041, 5.015, {15.0, 30.0});
  EXPECT_EQ(p.counts().late, 1u);
}

TEST(SetpointPlayout, TheOffsetFollowsTheFastestTransitAsALagAndThePlayedTimeNeverGoesBack) {
  SetpointPlayout p(PlayoutConfig{0.01, 0.0145, 2.0});
  p.push(100.000, 5.00, {0.0, 0.0});   // transit 95.000
  p.push(100.014, 5.01, {10.0, 0.0});  // 95.004; the first is still in the window: fastest 95.000
  EXPECT_NEAR(p.fastest_transit_s(), 95.000, kTol);
  expect_target(p.at(100.0245), {10.0, 0.0});  // the first at(): offset 95.000, 5.0145, past 5.01: held
  EXPECT_NEAR(p.offset_s(), 95.000, kTol);
  p.push(100.025, 5.02, {20.0, 0.0});  // 95.005; the first has left the window: fastest 95.004
  EXPECT_NEAR(p.fastest_transit_s(), 95.004, kTol);
  EXPECT_EQ(p.counts().late, 0u);
  // 0.5 ms later the offset has moved 0.0005 / 2 of the way: 95.000001, so 5.014999: 14.999, where a
  // jump to 95.004 would have played 5.011 (and held the target for 3.5 ms).
  expect_target(p.at(100.025), {14.999, 0.0});
  EXPECT_NEAR(p.offset_s(), 95.000001, kTol);
  // A clock read that goes back plays no earlier time: the target holds.
  expect_target(p.at(100.0249), {14.999, 0.0});
  // After 2 s (the time constant and more) the offset is the fastest transit.
  p.push(102.004, 7.00, {30.0, 0.0});  // 95.004
  p.at(101.0);
  expect_target(p.at(103.0), {30.0, 0.0});
  EXPECT_NEAR(p.offset_s(), 95.004, kTol);
}

TEST(SetpointPlayout, AStampThatDoesNotIncreaseStartsANewTimeline) {
  SetpointPlayout p(PlayoutConfig{0.02, 1.0});
  p.push(100.00, 5.00, {0.0, 0.0});
  p.push(100.01, 5.01, {10.0, 0.0});
  p.push(100.02, 5.01, {99.0, 1.0});  // the same stamp again
  EXPECT_EQ(p.counts().restarts, 1u);
  expect_target(p.at(100.02), {99.0, 1.0});
  p.push(100.03, 2.00, {50.0, 2.0});  // back in time: a restarted sender
  EXPECT_EQ(p.counts().restarts, 2u);
  EXPECT_NEAR(p.fastest_transit_s(), 98.03, kTol);  // the old transits are gone with the old timeline
  expect_target(p.at(100.03), {50.0, 2.0});
}

TEST(SetpointPlayout, AFullRingDropsTheOldestAndCountsTheUnplayed) {
  SetpointPlayout p(PlayoutConfig{0.02, 10.0});
  for (std::size_t k = 0; k < SetpointPlayout::kCapacity + 2; ++k)
    p.push(100.0 + 0.01 * static_cast<double>(k), 5.0 + 0.01 * static_cast<double>(k),
           {static_cast<double>(k), 0.0});
  EXPECT_EQ(p.counts().dropped, 2u);
  // The oldest kept is k = 2.
  expect_target(p.at(99.0), {2.0, 0.0});
}

TEST(SetpointPlayout, ResetForgetsTheSetpointsAndKeepsTheCounts) {
  SetpointPlayout p(PlayoutConfig{0.02, 1.0});
  p.push(100.00, 5.00, {0.0, 0.0});
  p.push(100.01, 5.00, {1.0, 0.0});
  p.reset();
  EXPECT_FALSE(p.at(100.02).has_value());
  EXPECT_EQ(p.counts().restarts, 1u);
  EXPECT_EQ(p.counts().pushed, 2u);
  // After a reset an older stamp is no restart: the timeline is new.
  p.push(100.03, 1.00, {3.0, 0.0});
  EXPECT_EQ(p.counts().restarts, 1u);
}

TEST(SetpointPlayout, CubicIsTheUniformBSplineOfTheSetpoints) {
  SetpointPlayout p(PlayoutConfig{0.0, 1.0, 2.0, PlayoutInterpolation::kCubic});
  p.push(100.00, 5.00, {0.0, 0.0});  // transit 95.0 for all
  p.push(100.01, 5.01, {6.0, 10.0});
  p.push(100.02, 5.02, {12.0, 20.0});
  p.push(100.03, 5.03, {24.0, 30.0});
  // 5.015: the segment from 5.01 to 5.02 at u = 1/2, weights (1, 23, 23, 1) / 48 on 0, 6, 12, 24:
  // (0 + 138 + 276 + 24) / 48 = 9.125; the knee's points lie on a line, which the spline reproduces: 15.
  expect_target(p.at(100.015), {9.125, 15.0});
  // 5.02 exactly: the knot, (6 + 4 * 12 + 24) / 6 = 13.
  expect_target(p.at(100.02), {13.0, 20.0});
  EXPECT_EQ(p.counts().underflows, 0u);
  // 5.025: its segment needs the setpoint after 5.03, not there yet: 5.03 is repeated, and counted.
  // Weights (1, 23, 23, 1) / 48 on 6, 12, 24, 24: (6 + 276 + 552 + 24) / 48 = 17.875.
  expect_target(p.at(100.025), {17.875, 1190.0 / 48.0});  // the knee: 10, 20, 30, 30
  EXPECT_EQ(p.counts().underflows, 1u);
}

TEST(SetpointPlayout, ABadConfigurationNamesItsParameter) {
  EXPECT_THROW(
      {
        try {
          SetpointPlayout p(PlayoutConfig{-0.001, 1.0});
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("control.setpoint_delay_s"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
  EXPECT_THROW(SetpointPlayout(PlayoutConfig{0.02, 0.0}), InputError);
  EXPECT_THROW(SetpointPlayout(PlayoutConfig{0.02, 1.0, 0.0}), InputError);
  EXPECT_THROW(SetpointPlayout(PlayoutConfig{std::nan(""), 1.0}), InputError);
}

// The defect: a 100 Hz ramp whose setpoints arrive within +-0.5 ms of the 100 Hz tick, alternately just
// before and just after it. Taking the latest arrived (a zero-order hold) gives the tick steps of 0 and 2
// setpoints; the playout gives one step every period.
TEST(SetpointPlayout, SetpointsInStepWithTheTickAdvanceOneStepEveryPeriod) {
  constexpr double kH = 0.01, kSlope = 1.0;  // 1 degree per setpoint
  const auto arrival = [](int k) {
    const double jitter = (k % 4 == 0 || k % 4 == 3) ? -0.0004 : 0.0004;  // around the tick at k * kH
    return 100.0 + k * kH + 0.0001 + jitter;
  };
  const auto run = [&](bool use_playout) {
    SetpointPlayout p(PlayoutConfig{0.02, 1.0});
    std::vector<double> steps;
    int next = 0;
    double latest = 0.0, before = 0.0;
    for (int tick = 1; tick < 200; ++tick) {
      const double now = 100.0 + tick * kH;
      for (; arrival(next) <= now; ++next) {
        p.push(arrival(next), 5.0 + next * kH, {kSlope * next, 0.0});
        latest = kSlope * next;
      }
      const double target = use_playout ? (*p.at(now))[0] : latest;
      if (tick > 10) steps.push_back(target - before);
      before = target;
    }
    return std::make_pair(steps, p.counts());
  };
  const auto [held, unused] = run(false);
  int zero = 0, two = 0;
  for (double s : held) {
    zero += std::abs(s) < kTol;
    two += std::abs(s - 2.0) < kTol;
  }
  EXPECT_GT(zero, 40) << "the zero-order hold should show the defect";
  EXPECT_GT(two, 40);
  const auto [played, counts] = run(true);
  for (double s : played) EXPECT_NEAR(s, kSlope, kTol);
  EXPECT_EQ(counts.underflows, 0u);
  EXPECT_EQ(counts.late, 0u);
}

}  // namespace
}  // namespace rehab::safety
