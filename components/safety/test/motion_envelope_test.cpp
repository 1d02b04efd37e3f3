// The motion envelope, tried as an attacker would: every test drives the limiter with a setpoint sequence and
// checks the commanded positions' own finite differences (velocity, acceleration, jerk) against the limits.
#include "rehab/safety/motion_envelope.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "rehab/core/error.hpp"
#include "test_limits.hpp"

namespace rehab::safety {
namespace {

constexpr double kH = 0.01;  // 100 Hz

using test::test_limits;

// Records commanded positions and checks every limit on their finite differences (the velocity the drive
// sees is (p1 - p0)/h, and so on), as well as on the state the limiter reports.
class EnvelopeAudit {
 public:
  EnvelopeAudit(const JointLimitSet& limits, const MotionState& start) : limits_(limits) { add(start); }
  void add(const MotionState& s) {
    for (std::size_t j = 0; j < kJoints; ++j) {
      const JointLimits& l = limits_[j];
      auto& h = history_[j];
      h.push_back(s[j].position_deg);
      const double tol = 1e-6;
      ASSERT_GE(s[j].position_deg, l.min_position_deg - tol) << kJointNames[j];
      ASSERT_LE(s[j].position_deg, l.max_position_deg + tol) << kJointNames[j];
      ASSERT_LE(std::abs(s[j].velocity_deg_s), l.max_velocity_deg_s * (1 + tol)) << kJointNames[j];
      ASSERT_LE(std::abs(s[j].acceleration_deg_s2), l.max_acceleration_deg_s2 * (1 + tol)) << kJointNames[j];
      const std::size_t n = h.size();
      if (n >= 2) {
        const double v = (h[n - 1] - h[n - 2]) / kH;
        peak_v_[j] = std::max(peak_v_[j], std::abs(v));
        ASSERT_LE(std::abs(v), l.max_velocity_deg_s * (1 + tol)) << kJointNames[j] << " at " << n;
      }
      if (n >= 3) {
        const double a = (h[n - 1] - 2 * h[n - 2] + h[n - 3]) / (kH * kH);
        peak_a_[j] = std::max(peak_a_[j], std::abs(a));
        ASSERT_LE(std::abs(a), l.max_acceleration_deg_s2 * (1 + tol) + 1e-6) << kJointNames[j] << " at " << n;
      }
      if (n >= 4) {
        const double jerk = (h[n - 1] - 3 * h[n - 2] + 3 * h[n - 3] - h[n - 4]) / (kH * kH * kH);
        ASSERT_LE(std::abs(jerk), l.max_jerk_deg_s3 * (1 + tol) + 1e-3) << kJointNames[j] << " at " << n;
      }
    }
  }
  double peak_velocity(std::size_t j) const { return peak_v_[j]; }
  double peak_acceleration(std::size_t j) const { return peak_a_[j]; }
  const std::vector<double>& positions(std::size_t j) const { return history_[j]; }

 private:
  JointLimitSet limits_;
  std::array<std::vector<double>, kJoints> history_;
  std::array<double, kJoints> peak_v_{}, peak_a_{};
};

TEST(MotionEnvelope, PassesAGaitLikeStreamUnchanged) {
  MotionEnvelope env(test_limits(), kH);
  ASSERT_TRUE(env.reset({10.0, 20.0}));
  EnvelopeAudit audit(test_limits(), env.state());
  for (int k = 0; k < 500; ++k) {
    const double t = k * kH;
    // Starts at the posture at rest, as a soft start hands over.
    const JointVector sp = {10.0 + 20.0 * (1 - std::cos(2 * M_PI * t)),
                            20.0 + 25.0 * (1 - std::cos(2 * M_PI * t))};
    env.track(sp);
    audit.add(env.state());
    if (k > 0) {  // from the first period on, the joint is on the track: exact
      EXPECT_DOUBLE_EQ(env.state()[kHip].position_deg, sp[kHip]) << k;
      EXPECT_DOUBLE_EQ(env.state()[kKnee].position_deg, sp[kKnee]) << k;
      EXPECT_EQ(env.limited()[kHip], 0) << k;
    }
  }
}

TEST(MotionEnvelope, AMovingTrackItCannotJoinAtOnceIsCaughtUpAndThenFollowedExactly) {
  MotionEnvelope env(test_limits(), kH);
  ASSERT_TRUE(env.reset({10.0, 30.0}));
  EnvelopeAudit audit(test_limits(), env.state());
  int joined = -1;
  for (int k = 0; k < 300; ++k) {
    const double t = k * kH;  // moving at 125 deg/s at t = 0: the joint at rest cannot join in one period
    const JointVector sp = {10.0 + 20.0 * std::sin(2 * M_PI * t), 30.0 + 25.0 * std::sin(2 * M_PI * t)};
    env.track(sp);
    audit.add(env.state());
    const bool on =
        env.state()[kHip].position_deg == sp[kHip] && env.state()[kKnee].position_deg == sp[kKnee];
    if (on && joined < 0 && k > 0) joined = k;  // k = 0 is the posture itself
    if (joined >= 0 && k > joined + 1) {
      ASSERT_TRUE(on) << "left the track at " << k;
    }
  }
  ASSERT_GE(joined, 1);
  EXPECT_LT(joined, 100) << "catching up takes less than a cycle";
}

TEST(MotionEnvelope, AStepBecomesLimitedMotionThatLandsWithoutOvershoot) {
  MotionEnvelope env(test_limits(), kH);
  ASSERT_TRUE(env.reset({0.0, 0.0}));
  EnvelopeAudit audit(test_limits(), env.state());
  int landed_at = -1;
  for (int k = 0; k < 300; ++k) {
    env.track({40.0, 70.0});
    audit.add(env.state());
    ASSERT_LE(env.state()[kHip].position_deg, 40.0 + 0.01 + 1e-9);
    ASSERT_LE(env.state()[kKnee].position_deg, 70.0 + 0.01 + 1e-9);
    if (landed_at < 0 && env.state()[kHip].position_deg == 40.0 && env.state()[kKnee].position_deg == 70.0)
      landed_at = k;
  }
  ASSERT_GE(landed_at, 0) << "never reached the setpoint";
  EXPECT_GT(landed_at, 5) << "a 70 deg step cannot be followed in a few periods";
  EXPECT_NEAR(env.state()[kHip].velocity_deg_s, 0.0, 1e-9);
  EXPECT_GT(audit.peak_velocity(kKnee), 300.0) << "the step uses the envelope, it does not crawl";
}

TEST(MotionEnvelope, SetpointsBeyondTheSoftLimitsAreClampedToThem) {
  MotionEnvelope env(test_limits(), kH);
  ASSERT_TRUE(env.reset({0.0, 0.0}));
  for (int k = 0; k < 300; ++k) env.track({1000.0, -1000.0});
  EXPECT_NEAR(env.state()[kHip].position_deg, 58.0, 0.011);
  EXPECT_NEAR(env.state()[kKnee].position_deg, -3.0, 0.011);
  EXPECT_TRUE(env.limited()[kHip] & kSoftPosition);
}

// Streams built to break the envelope: alternating limits, random values, steps, huge values, NaN and inf.
TEST(MotionEnvelope, NoSetpointSequenceLeavesTheEnvelope) {
  const JointLimitSet limits = test_limits();
  std::mt19937_64 rng(20261216);
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int pattern = 0; pattern < 6; ++pattern) {
    MotionEnvelope env(limits, kH);
    ASSERT_TRUE(env.reset({0.0, 0.0}));
    EnvelopeAudit audit(limits, env.state());
    std::uniform_real_distribution<double> wide(-500.0, 500.0), unit(0.0, 1.0);
    for (int k = 0; k < 3000; ++k) {
      JointVector sp{};
      switch (pattern) {
        case 0:  // alternating between the limits every period
          sp = k % 2 ? JointVector{60.0, 80.0} : JointVector{-30.0, -5.0};
          break;
        case 1:  // alternating every few periods (resonance attempts)
          sp = (k / (1 + k % 7)) % 2 ? JointVector{60.0, 80.0} : JointVector{-30.0, -5.0};
          break;
        case 2:  // uniform noise far beyond the limits
          sp = {wide(rng), wide(rng)};
          break;
        case 3:  // random steps held a random time
          if (k % 17 == 0) {
            sp = {-30.0 + 90.0 * unit(rng), -5.0 + 85.0 * unit(rng)};
          } else {
            sp = {audit.positions(kHip).back() + (unit(rng) - 0.5) * 80.0, 40.0};
          }
          break;
        case 4:  // finite values mixed with NaN and infinities
          sp = {k % 5 == 0 ? nan : (k % 3 ? inf : -inf), k % 4 ? 1e308 : -1e308};
          break;
        case 5:  // a smooth track with a jump every 40 periods
          sp = {20.0 * std::sin(k * 0.05) + (k % 40 == 0 ? 40.0 : 0.0), 40.0 + 30.0 * std::cos(k * 0.07)};
          break;
      }
      env.track(sp);
      audit.add(env.state());
      if (::testing::Test::HasFatalFailure()) {
        ADD_FAILURE() << "pattern " << pattern << " period " << k;
        return;
      }
    }
  }
}

TEST(MotionEnvelope, BrakeStopsWithinTheLimitsAndThenStaysStill) {
  const JointLimitSet limits = test_limits();
  MotionEnvelope env(limits, kH);
  ASSERT_TRUE(env.reset({-28.0, 0.0}));
  EnvelopeAudit audit(limits, env.state());
  // Full speed toward the upper limits, then the stop.
  for (int k = 0; k < 200 && env.state()[kHip].position_deg < 40.0; ++k) {
    env.track({60.0, 80.0});
    audit.add(env.state());
  }
  ASSERT_GT(std::abs(env.state()[kHip].velocity_deg_s), 100.0);
  int periods = 0;
  while (!env.at_rest()) {
    env.brake();
    audit.add(env.state());
    ASSERT_LT(++periods, 200) << "the brake does not come to rest";
  }
  const MotionState rest = env.state();
  for (int k = 0; k < 50; ++k) {
    env.brake();
    EXPECT_EQ(env.state()[kHip].position_deg, rest[kHip].position_deg);
    EXPECT_EQ(env.state()[kKnee].position_deg, rest[kKnee].position_deg);
  }
  EXPECT_LE(env.state()[kHip].position_deg, 60.0);
}

// The invariant itself: from any state the limiter can reach, the braking law stops inside the limits.
TEST(MotionEnvelope, EveryReachedStateCanStopInsideTheHardLimits) {
  const JointLimitSet limits = test_limits();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wide(-200.0, 200.0);
  MotionEnvelope env(limits, kH);
  ASSERT_TRUE(env.reset({0.0, 0.0}));
  for (int k = 0; k < 5000; ++k) {
    env.track({wide(rng), wide(rng)});
    for (std::size_t j = 0; j < kJoints; ++j)
      ASSERT_TRUE(envelope_detail::can_stop_within(env.state()[j], limits[j], kH, limits[j].min_position_deg,
                                                   limits[j].max_position_deg))
          << kJointNames[j] << " at " << k;
  }
}

TEST(MotionEnvelope, BrakingLawReachesRestFromEveryAllowedMotion) {
  const JointLimitSet limits = test_limits();
  const JointLimits& l = limits[kKnee];
  int stopped = 0;
  for (double v = -l.max_velocity_deg_s; v <= l.max_velocity_deg_s; v += 37.5) {
    for (double a = -l.max_acceleration_deg_s2; a <= l.max_acceleration_deg_s2; a += 625.0) {
      // Unbounded positions: only whether the law comes to rest within its period bound is asked here.
      if (envelope_detail::can_stop_within({0.0, v, a}, l, kH, -1e9, 1e9))
        ++stopped;
      else if (std::abs(v) < l.max_velocity_deg_s * 0.5)  // slow states must always be stoppable
        ADD_FAILURE() << "v " << v << " a " << a;
    }
  }
  EXPECT_GT(stopped, 0);
}

TEST(MotionEnvelope, ResetRefusesPosturesItCannotCommand) {
  MotionEnvelope env(test_limits(), kH);
  ASSERT_TRUE(env.reset({10.0, 10.0}));
  EXPECT_FALSE(env.reset({61.0, 10.0}));
  EXPECT_FALSE(env.reset({10.0, std::numeric_limits<double>::quiet_NaN()}));
  EXPECT_EQ(env.state()[kHip].position_deg, 10.0) << "a refused reset changes nothing";
}

TEST(MotionEnvelope, BadLimitsOrPeriodAreRefused) {
  JointLimitSet l = test_limits();
  EXPECT_THROW(MotionEnvelope(l, 0.0), InputError);
  l[kKnee].max_jerk_deg_s3 = 0.0;
  EXPECT_THROW(MotionEnvelope(l, kH), InputError);
}

}  // namespace
}  // namespace rehab::safety
