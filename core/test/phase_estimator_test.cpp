// ArmPhaseLock on planted shoulder signals: it follows a pace change inside a cycle, never plays backwards,
// moves by bounded steps, and restarts at 0 on a resync.
#include "rehab/core/phase_estimator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace rehab {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kRate = 100.0;

// Shoulder = 10 + 20 sin(2 pi a(t)) with a(t) the true phase in cycles; the segmenter's boundary is emulated
// at every integer of a(t) (the phase-0 event), where the lock is resynced.
struct PlantedRun {
  std::vector<double> t, true_phase, played;
};

PlantedRun replay(double (*phase_of)(double), double seconds, const PhaseParams& params = {}) {
  ArmPhaseLock lock(params, -10.0, 30.0, 1.0);
  PlantedRun r;
  double last_cycle = std::floor(phase_of(0.0));
  for (int i = 0; i <= static_cast<int>(seconds * kRate); ++i) {
    const double t = i / kRate;
    const double a = phase_of(t);
    lock.push(t, 10.0 + 20.0 * std::sin(2.0 * kPi * a), true);
    if (std::floor(a) != last_cycle) {
      last_cycle = std::floor(a);
      lock.resync();
    }
    r.t.push_back(t);
    r.true_phase.push_back(a - std::floor(a));
    r.played.push_back(lock.phase());
  }
  return r;
}

// 1 Hz until 4 s, then 30 % faster (1.3 Hz): a change of pace in the middle of a cycle (at phase 0.25 of it).
double faster(double t) { return t < 4.25 ? t : 4.25 + 1.3 * (t - 4.25); }
double slower(double t) { return t < 4.25 ? t : 4.25 + 0.7 * (t - 4.25); }

double error_cycles(double played, double truth) {
  double e = played - truth;
  e -= std::round(e);  // circular: 0.99 vs 0.01 is 0.02 apart
  return std::abs(e);
}

class PaceChangeInsideACycle : public ::testing::TestWithParam<double (*)(double)> {};

TEST_P(PaceChangeInsideACycle, PhaseErrorStaysBounded) {
  const PlantedRun r = replay(GetParam(), 10.0);
  double worst = 0.0, worst_elapsed = 0.0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < 2.0) continue;  // the rate filter and normalisation settle in the first cycles
    worst = std::max(worst, error_cycles(r.played[i], r.true_phase[i]));
  }
  // The clock-based playback (elapsed / last cycle's duration) of the cycle in which the pace changes.
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < 4.25 || r.true_phase[i] < 0.25 || r.true_phase[i] > 0.999) continue;
    if (GetParam()(r.t[i]) >= 5.0) break;  // only that cycle
    const double elapsed = r.t[i] - 4.0;   // the cycle started at 4 s, the last one lasted 1 s
    worst_elapsed = std::max(worst_elapsed, error_cycles(std::min(elapsed, 1.0), r.true_phase[i]));
  }
  EXPECT_LT(worst, 0.06);                 // within 6 % of a cycle at every sample
  EXPECT_GT(worst_elapsed, 2.0 * worst);  // and clearly better than the clock
}
INSTANTIATE_TEST_SUITE_P(Paces, PaceChangeInsideACycle, ::testing::Values(&faster, &slower));

TEST(ArmPhaseLock, NeverBackwardsBoundedStepAndInUnitRange) {
  PhaseParams p;
  p.max_speed = 2.0;
  // A noisy arm: the portrait jitters, the played phase must not.
  ArmPhaseLock lock(p, -10.0, 30.0, 1.0);
  double prev = 0.0;
  unsigned seed = 12345;
  for (int i = 0; i < 1000; ++i) {
    const double t = i / kRate;
    seed = seed * 1103515245u + 12345u;
    const double noise = 3.0 * ((seed >> 16) % 1000 / 1000.0 - 0.5);
    const double phase = lock.push(t, 10.0 + 20.0 * std::sin(2.0 * kPi * t) + noise, true);
    if (i % 100 == 0) {
      lock.resync();
      prev = 0.0;
      EXPECT_EQ(lock.phase(), 0.0);
      continue;
    }
    EXPECT_GE(phase, prev) << "t = " << t;
    EXPECT_LE(phase - prev, p.max_speed / kRate + 1e-12) << "t = " << t;
    EXPECT_LE(phase, 1.0);
    prev = phase;
  }
}

TEST(ArmPhaseLock, HoldsWhenTheArmStopsAndAtOneWhenTheCycleOutlastsIt) {
  ArmPhaseLock lock(PhaseParams{}, -10.0, 30.0, 1.0);
  double t = 0.0;
  for (; t < 3.0; t += 0.01) {
    lock.push(t, 10.0 + 20.0 * std::sin(2.0 * kPi * t), true);
    if (std::abs(t - std::round(t)) < 1e-9 && t > 0.5) lock.resync();
  }
  lock.resync();
  // Arm at rest at the cycle start: the phase does not run on by itself.
  for (int i = 0; i < 100; ++i, t += 0.01) lock.push(t, 10.0, true);
  EXPECT_LT(lock.phase(), 0.3);
  // Rate-rejected samples leave the estimate alone; the played phase, at rest with the arm, stays.
  const double before = lock.phase();
  const double estimate = lock.estimate();
  lock.push(t + 0.01, 500.0, false);
  EXPECT_EQ(lock.estimate(), estimate);
  EXPECT_NEAR(lock.phase(), before, 1e-4);
  // Two full swings without a boundary: the phase stops at 1, it does not wrap on its own.
  for (int i = 0; i < 200; ++i, t += 0.01) lock.push(t, 10.0 + 20.0 * std::sin(2.0 * kPi * t), true);
  EXPECT_EQ(lock.phase(), 1.0);
  lock.resync();
  EXPECT_EQ(lock.phase(), 0.0);
}

// The played phase's rate is continuous: a hold (the arm stops) ends, and a catch-up (the estimate jumps
// ahead) starts, with a rate that changes by at most one mean rate per follow_s, never at once.
TEST(ArmPhaseLock, HoldsEndAndCatchUpsStartWithoutAStepInRate) {
  PhaseParams p;  // follow_s = 0.1, max_speed = 2
  ArmPhaseLock lock(p, -10.0, 30.0, 1.0);
  double t = 0.0, prev = 0.0, prev_speed = 1.0, worst_change = 0.0, worst_step = 0.0;
  auto shoulder = [](double a) { return 10.0 + 20.0 * std::sin(2.0 * kPi * a); };
  auto push = [&](double a) {
    const double phase = lock.push(t, shoulder(a), true);
    const double speed = (phase - prev) * kRate;
    if (t > 1.0) {  // after the first cycle warmed the portrait up
      worst_change = std::max(worst_change, std::abs(speed - prev_speed));
      worst_step = std::max(worst_step, phase - prev);
      EXPECT_GE(phase, prev) << "t = " << t;
    }
    prev = phase;
    prev_speed = speed;
    t += 1.0 / kRate;
  };
  for (int i = 0; i < 100; ++i) push(t);
  lock.resync();
  prev = 0.0;
  // Half a cycle, then the arm holds still for 0.3 s, then it jumps 0.2 of a cycle ahead and goes on.
  double a = 0.0;
  for (int i = 0; i < 50; ++i, a += 0.01) push(a);
  for (int i = 0; i < 30; ++i) push(a);
  for (a += 0.2; a < 0.99; a += 0.01) push(a);
  EXPECT_LE(worst_change, 1.0 / (p.follow_s * kRate) + 1e-9);  // one mean rate per follow_s
  EXPECT_LE(worst_step, p.max_speed / kRate + 1e-12);
  EXPECT_GT(prev, 0.9);  // it did catch up
  // The former play (follow_s = 0) steps in rate at the same places: the bound above is the new play's.
  PhaseParams former = p;
  former.follow_s = 0.0;
  ArmPhaseLock old_lock(former, -10.0, 30.0, 1.0);
  double old_prev = 0.0, old_prev_speed = 1.0, old_worst = 0.0;
  t = 0.0;
  for (int i = 0; i < 100; ++i, t += 0.01) old_lock.push(t, shoulder(t), true);
  old_lock.resync();
  a = 0.0;
  auto old_push = [&](double arm) {
    const double phase = old_lock.push(t, shoulder(arm), true);
    old_worst = std::max(old_worst, std::abs((phase - old_prev) * kRate - old_prev_speed));
    old_prev_speed = (phase - old_prev) * kRate;
    old_prev = phase;
    t += 0.01;
  };
  for (int i = 0; i < 50; ++i, a += 0.01) old_push(a);
  for (int i = 0; i < 30; ++i) old_push(a);
  for (a += 0.2; a < 0.99; a += 0.01) old_push(a);
  EXPECT_GT(old_worst, 1.5);  // from rest to the max_speed bound in one sample
}

// Unusable shoulder samples (a rate-gate rejection, a NaN) used to hold the played phase and let it jump
// by max_speed x the gap at the next usable one; now it moves on at its rate and never steps.
TEST(ArmPhaseLock, AGapOfUnusableSamplesIsCrossedAtTheRateNotJumped) {
  for (double follow : {0.1, 0.0}) {
    PhaseParams p;
    p.follow_s = follow;
    ArmPhaseLock lock(p, -10.0, 30.0, 1.0);
    double prev = 0.0, worst = 0.0;
    for (int i = 0; i <= 190; ++i) {
      const double t = i / kRate;
      if (i == 100) {
        lock.resync();
        prev = 0.0;
      }
      const bool usable = !(i >= 140 && i < 150);  // 0.1 s rejected by the rate gate
      const double phase = lock.push(t, usable ? 10.0 + 20.0 * std::sin(2.0 * kPi * t) : 500.0, usable);
      if (i > 100) worst = std::max(worst, phase - prev);
      prev = phase;
    }
    // Within the rate bound at every sample (it catches up with the arm after the gap, never in one step:
    // before, the first usable sample let it advance by max_speed x the 0.1 s gap, 0.2 of a cycle).
    EXPECT_LE(worst, p.max_speed / kRate + 1e-12) << "follow_s " << follow;
  }
}

// The learnt map: the mean time fraction per grid point, holes filled from their neighbours, pinned to 0 and
// 1 at the cycle's ends, never decreasing.
TEST(PhaseMapLearner, MeansPerPointHolesInterpolatedEndsPinnedNonDecreasing) {
  const int last = kPhaseMapPoints - 1;
  auto grid = [&](int j) { return static_cast<double>(j) / last; };
  PhaseMapLearner learner;
  for (int j = 0; j <= last; ++j) {
    if (j >= 5 && j <= 7) continue;  // a hole of three points
    const double f = grid(j) * grid(j);
    learner.add(grid(j) + 0.2 / last, f - 0.01);  // rounds to point j; two samples averaging to f
    learner.add(grid(j) - 0.2 / last, f + 0.01);
  }
  learner.add(grid(12), 0.0);  // one outlier: point 12 falls below point 11 and is lifted back to it
  const Eigen::VectorXd m = learner.map();
  ASSERT_EQ(m.size(), kPhaseMapPoints);
  EXPECT_EQ(m[0], 0.0);
  EXPECT_EQ(m[last], 1.0);
  for (int j : {1, 4, 8, 11, 15, 19}) EXPECT_NEAR(m[j], grid(j) * grid(j), 1e-12) << j;
  for (int j = 5; j <= 7; ++j)  // linear between points 4 and 8
    EXPECT_NEAR(m[j], m[4] + (m[8] - m[4]) * (j - 4) / 4.0, 1e-12) << j;
  EXPECT_EQ(m[12], m[11]);
  for (int j = 1; j <= last; ++j) EXPECT_GE(m[j], m[j - 1]) << j;
  // Nothing learnt at all: the identity.
  EXPECT_TRUE(PhaseMapLearner().map().isApprox(identity_phase_map()));
}

// With a non-identity map the played phase is the map at the portrait's progress; resync with a closed
// cycle's trough, peak and duration renormalises, so a cycle of another range and pace plays the same way.
TEST(ArmPhaseLock, PlaysTheMapAndFollowsTheClosedCyclesNormalisation) {
  Eigen::VectorXd map(kPhaseMapPoints);
  for (int j = 0; j < kPhaseMapPoints; ++j) {
    const double p = static_cast<double>(j) / (kPhaseMapPoints - 1);
    map[j] = p * p;  // the second half of the portrait's turn takes three quarters of the time
  }
  auto run_cycle = [](ArmPhaseLock& lock, double centre, double half_range, double duration, double t0) {
    std::vector<std::pair<double, double>> estimate_and_played;
    for (int i = 1; i <= static_cast<int>(duration * kRate); ++i) {
      const double t = i / kRate;
      lock.push(t0 + t, centre + half_range * std::sin(2.0 * kPi * t / duration), true);
      estimate_and_played.emplace_back(lock.estimate(), lock.phase());
    }
    return estimate_and_played;
  };
  PhaseParams params;
  params.max_speed = 100.0;  // the step bound out of the way: this test is about the map
  params.follow_s = 0.0;     // and so is the rate's smoothing
  ArmPhaseLock identity(params, -10.0, 30.0, 1.0);
  ArmPhaseLock mapped(params, -10.0, 30.0, 1.0, map);
  // A first cycle warms the rate filter up (the mapper does not play before its first boundary either).
  for (ArmPhaseLock* lock : {&identity, &mapped}) {
    (void)run_cycle(*lock, 10.0, 20.0, 1.0, 0.0);
    lock->resync();
  }
  const auto a = run_cycle(identity, 10.0, 20.0, 1.0, 1.0);
  const auto b = run_cycle(mapped, 10.0, 20.0, 1.0, 1.0);
  ASSERT_EQ(a.size(), b.size());
  int compared = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double e = b[i].first;
    if (e < 0.1 || e > 0.9) continue;                       // away from the clamps at the ends
    EXPECT_NEAR(a[i].second, std::min(1.0, e), 0.02) << i;  // identity: played = estimate
    EXPECT_NEAR(b[i].second, e * e, 0.02) << i;             // the map (linear between its points)
    ++compared;
  }
  EXPECT_GT(compared, 50);
  // A slower, smaller next cycle after a resync with its normalisation: the same played curve in phase.
  mapped.resync(0.0, 20.0, 2.0);
  const auto c = run_cycle(mapped, 10.0, 10.0, 2.0, 2.0);
  ASSERT_EQ(c.size(), 2 * b.size());
  // Both cycles against the map at their true phase (the rate filter's lag and the renormalisation's
  // transient stay within a few per cent of the cycle).
  double worst_first = 0.0, worst_second = 0.0;
  for (std::size_t i = 10; i + 10 < b.size(); ++i) {
    const double p = (i + 1) / kRate;  // true phase of b[i] and of c[2 i + 1]
    worst_first = std::max(worst_first, std::abs(b[i].second - p * p));
    worst_second = std::max(worst_second, std::abs(c[2 * i + 1].second - p * p));
  }
  std::printf("worst |played - map(true phase)|: first cycle %.4f, second %.4f\n", worst_first, worst_second);
  EXPECT_LT(worst_first, 0.05);
  EXPECT_LT(worst_second, 0.05);
}

}  // namespace
}  // namespace rehab
