// ArmPhaseLock on planted shoulder signals: it follows a pace change inside a cycle, never plays backwards,
// moves by bounded steps, and restarts at 0 on a resync.
#include "rehab/core/phase_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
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
  // Rate-rejected samples change nothing.
  const double before = lock.phase();
  lock.push(t + 0.01, 500.0, false);
  EXPECT_EQ(lock.phase(), before);
  // Two full swings without a boundary: the phase stops at 1, it does not wrap on its own.
  for (int i = 0; i < 200; ++i, t += 0.01) lock.push(t, 10.0 + 20.0 * std::sin(2.0 * kPi * t), true);
  EXPECT_EQ(lock.phase(), 1.0);
  lock.resync();
  EXPECT_EQ(lock.phase(), 0.0);
}

}  // namespace
}  // namespace rehab
