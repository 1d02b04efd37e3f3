// Synthetic walking for tests: sinusoidal arm and leg channels with a known period per cycle, so every
// step of the method can be checked against planted truth.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "rehab/core/trial.hpp"

namespace rehab::test {

struct SyntheticGait {
  std::vector<double> periods_s;  // one entry per cycle, played in order
  double rate_hz = 100.0;
  double shoulder_amp = 20.0, shoulder_mid = -10.0;
  double elbow_amp = 8.0, elbow_mid = 30.0;
  double noise_deg = 0.0;
  unsigned seed = 7;
  // Leg amplitudes follow the arm's, cycle by cycle, when set: hip amplitude = 15 + 0.5 * (shoulder amp -
  // 20).
  std::vector<double> shoulder_amp_per_cycle;
};

inline Trial make_trial(const SyntheticGait& g) {
  constexpr double kTwoPi = 6.283185307179586;
  Trial t;
  t.name = "synthetic";
  t.source_format = "synthetic";
  t.rate_hz = g.rate_hz;
  std::mt19937 rng(g.seed);
  std::normal_distribution<double> noise(0.0, g.noise_deg > 0 ? g.noise_deg : 1.0);
  double t0 = 0.0;
  std::size_t i = 0;
  for (std::size_t c = 0; c < g.periods_s.size(); ++c) {
    const double P = g.periods_s[c];
    const double sa = c < g.shoulder_amp_per_cycle.size() ? g.shoulder_amp_per_cycle[c] : g.shoulder_amp;
    while (static_cast<double>(i) / g.rate_hz < t0 + P) {
      const double time = static_cast<double>(i) / g.rate_hz;
      const double ph = (time - t0) / P;  // 0..1 within this cycle
      const auto n = [&] { return g.noise_deg > 0 ? noise(rng) : 0.0; };
      t.time_s.push_back(time);
      // Shoulder: -cos so that each cycle starts at the trough and rises through the middle at ph = 0.25.
      t.angle(Channel::kShoulder).push_back(g.shoulder_mid - sa * std::cos(kTwoPi * ph) + n());
      t.angle(Channel::kElbow).push_back(g.elbow_mid - g.elbow_amp * std::cos(kTwoPi * ph + 0.3) + n());
      const double hip_amp = 15.0 + 0.5 * (sa - 20.0);
      t.angle(Channel::kHip).push_back(10.0 - hip_amp * std::cos(kTwoPi * ph + 0.2) + n());
      t.angle(Channel::kKnee).push_back(30.0 - 28.0 * std::cos(kTwoPi * ph - 1.0) + 0.1 * sa + n());
      ++i;
    }
    t0 += P;
  }
  return t;
}

}  // namespace rehab::test
