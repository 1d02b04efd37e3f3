// The played (concurrent) error of each closed arm cycle: what the rig plays at t against the real leg at
// the same t, as Summary::hip_concurrent pools it (docs/METRICS.md), kept per cycle so that modes can be
// compared cycle by cycle (paired_difference.hpp).
//
//   for (const rehab::PlayedCycle& c : rehab::played_cycles(trial, run)) use(c.begin, c.hip_rmse_deg);
//   for (const rehab::PairedCycle& p : rehab::paired_cycles(trial, run_a, run_b)) use(p.a, p.b);
#pragma once

#include <cstddef>
#include <vector>

#include "rehab/core/evaluation.hpp"

namespace rehab {

struct PlayedCycle {
  std::size_t begin = 0;  // the arm cycle's first sample: the same cycle in every mode (the arm decides)
  double t_begin_s = 0.0;
  double duration_s = 0.0;
  double hip_rmse_deg = 0.0;
  double knee_rmse_deg = 0.0;
  std::size_t samples = 0;
};

// Every closed arm cycle of `run` whose every sample has a valid setpoint and a finite real hip and knee
// (a cycle with a hold in it, e.g. before the first restoration plays, is left out), in time order.
std::vector<PlayedCycle> played_cycles(const Trial& trial, const TrialRun& run);

// One arm cycle played whole by two runs of the same trial (two modes, or two models).
struct PairedCycle {
  PlayedCycle a;
  PlayedCycle b;
};

// The cycles of `trial` that both runs played whole, the same samples in both (first sample and length),
// in time order. With one model the arm decides the cycles, so every mode has the same ones; two models can
// segment the arm differently (their rate bounds differ), and a cycle only one of them closed is left out.
std::vector<PairedCycle> paired_cycles(const Trial& trial, const TrialRun& a, const TrialRun& b);

}  // namespace rehab
