#include "rehab/core/played_cycles.hpp"

#include <cmath>
#include <map>
#include <utility>

namespace rehab {

std::vector<PlayedCycle> played_cycles(const Trial& trial, const TrialRun& run) {
  const auto& hip = trial.angle(Channel::kHip);
  const auto& knee = trial.angle(Channel::kKnee);
  std::vector<PlayedCycle> out;
  for (const CycleSpan& c : run.closed) {
    if (c.end <= c.begin || c.end > trial.size() || c.end > run.setpoints.size()) continue;
    PlayedCycle pc;
    pc.begin = c.begin;
    pc.t_begin_s = c.t_begin;
    pc.duration_s = c.duration();
    double hip_ss = 0.0, knee_ss = 0.0;
    bool complete = true;
    for (std::size_t i = c.begin; i < c.end && complete; ++i) {
      const LegSetpoint& sp = run.setpoints[i];
      complete = sp.valid && std::isfinite(hip[i]) && std::isfinite(knee[i]);
      if (!complete) break;
      hip_ss += (sp.hip_deg - hip[i]) * (sp.hip_deg - hip[i]);
      knee_ss += (sp.knee_deg - knee[i]) * (sp.knee_deg - knee[i]);
      ++pc.samples;
    }
    if (!complete) continue;
    pc.hip_rmse_deg = std::sqrt(hip_ss / static_cast<double>(pc.samples));
    pc.knee_rmse_deg = std::sqrt(knee_ss / static_cast<double>(pc.samples));
    out.push_back(pc);
  }
  return out;
}

std::vector<PairedCycle> paired_cycles(const Trial& trial, const TrialRun& a, const TrialRun& b) {
  std::map<std::pair<std::size_t, std::size_t>, PlayedCycle> of_b;  // by (first sample, samples)
  for (const PlayedCycle& c : played_cycles(trial, b)) of_b.emplace(std::make_pair(c.begin, c.samples), c);
  std::vector<PairedCycle> out;
  for (const PlayedCycle& c : played_cycles(trial, a)) {
    const auto match = of_b.find({c.begin, c.samples});
    if (match != of_b.end()) out.push_back({c, match->second});
  }
  return out;
}

}  // namespace rehab
