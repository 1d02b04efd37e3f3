#include "rehab/report/session.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include "rehab/core/cycles.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/features.hpp"
#include "rehab/core/played_cycles.hpp"

namespace rehab::report {

void Progress::step(const std::string& what, std::size_t done, std::size_t total) const {
  if (os_ == nullptr) return;
  if (terminal_) {
    *os_ << "\r" << what << " " << done << "/" << total << (done == total ? "\n" : "") << std::flush;
  } else if (done == total || (every_ > 0 && done % every_ == 0)) {
    *os_ << what << " " << done << "/" << total << "\n";
  }
}

namespace {

void check_trial(const TrialRef& t) {
  require(t.trial != nullptr, "report: trial '" + t.path + "' has no data");
  require(t.model != nullptr, "report: trial '" + t.path + "' has no model to run it");
  require(std::abs(t.trial->rate_hz - t.model->rate_hz) < 1e-9,
          t.path + ": trial is at " + std::to_string(t.trial->rate_hz) + " Hz, its model at " +
              std::to_string(t.model->rate_hz) + " Hz");
  require(t.trial->side == t.model->side, t.path + ": trial is " + std::string(to_string(t.trial->side)) +
                                              " but its model is " + std::string(to_string(t.model->side)));
}

}  // namespace

Session replay(const std::vector<TrialRef>& trials, std::shared_ptr<const Model> summarised,
               MapperMode primary, const Progress& progress) {
  require(!trials.empty(), "report: no trials to replay");
  require(summarised != nullptr, "report: no model to summarise");
  Session s;
  s.model = std::move(summarised);
  s.primary = primary;
  std::map<MapperMode, Scorer> scorers;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    check_trial(trials[i]);
    SessionTrial st{trials[i], {}};
    for (MapperMode mode : all_mapper_modes()) {
      TrialRun run = run_online(trials[i].model, mode, *trials[i].trial);
      scorers[mode].add(*trials[i].model, *trials[i].trial, run);
      st.runs.emplace(mode, std::move(run));
    }
    s.trials.push_back(std::move(st));
    progress.step("report: replayed trial", i + 1, trials.size());
  }
  for (const auto& [mode, scorer] : scorers) s.summaries.emplace(mode, scorer.summary());
  return s;
}

const SessionTrial& featured_trial(const Session& session) {
  require(!session.trials.empty(), "report: the session holds no trials");
  std::map<std::string, int> scored;
  for (const CycleScore& c : session.summaries.at(session.primary).cycles) ++scored[c.trial];
  const SessionTrial* best = &session.trials.front();
  for (const SessionTrial& t : session.trials)
    if (scored[t.ref.trial->name] > scored[best->ref.trial->name]) best = &t;
  return *best;
}

std::vector<Eigen::Vector4d> table1_residuals(const Session& session) {
  std::set<std::pair<std::string, long>> scored;
  for (const CycleScore& c : session.summaries.at(session.primary).cycles) scored.insert({c.trial, c.cycle});
  std::vector<Eigen::Vector4d> out;
  for (const SessionTrial& st : session.trials) {
    const Trial& trial = *st.ref.trial;
    const Model& model = *st.ref.model;
    const auto masks = usable_masks(trial, model.rate_bounds, model.params.rate_filter);
    const auto& hip = trial.angle(Channel::kHip);
    const auto& knee = trial.angle(Channel::kKnee);
    const int w = model.params.features.smoothing_samples;
    for (const MappedCycle& mc : st.runs.at(session.primary).mapped) {
      if (!scored.count({trial.name, mc.id})) continue;
      const std::size_t b = mc.span.begin, n = mc.span.end - mc.span.begin;
      const Extremes real = leg_features(smoothed_min_max({&hip[b], &masks[2][b], n}, w),
                                         smoothed_min_max({&knee[b], &masks[3][b], n}, w));
      out.push_back(model.map.apply(mc.arm.value) - real.value);
    }
  }
  return out;
}

std::vector<ModeRanking> rank_against_baseline(const Session& session) {
  std::vector<ModeRanking> out;
  if (session.trials.empty() || !session.trials.front().runs.count(MapperMode::kBaseline)) return out;
  // Per mode, the pairs of each joint; cycles matched by their first sample (the arm decides them, so a
  // cycle is the same in every mode).
  std::map<MapperMode, std::array<std::vector<Pair>, 3>> pairs;
  for (std::size_t i = 0; i < session.trials.size(); ++i) {
    const SessionTrial& st = session.trials[i];
    for (const auto& [mode, run] : st.runs) {
      if (mode == MapperMode::kBaseline) continue;
      auto& p = pairs[mode];
      for (const PairedCycle& pc : paired_cycles(*st.ref.trial, run, st.runs.at(MapperMode::kBaseline))) {
        const PlayedCycle& c = pc.a;
        const PlayedCycle& r = pc.b;
        p[0].push_back({c.hip_rmse_deg, r.hip_rmse_deg, i});
        p[1].push_back({c.knee_rmse_deg, r.knee_rmse_deg, i});
        p[2].push_back({(c.hip_rmse_deg + c.knee_rmse_deg) / 2, (r.hip_rmse_deg + r.knee_rmse_deg) / 2, i});
      }
    }
  }
  for (const auto& [mode, p] : pairs)
    out.push_back({mode, paired_difference(p[0]), paired_difference(p[1]), paired_difference(p[2])});
  std::stable_sort(out.begin(), out.end(), [](const ModeRanking& a, const ModeRanking& b) {
    const bool fa = std::isfinite(a.both.mean), fb = std::isfinite(b.both.mean);
    return fa != fb ? fa : (fa && a.both.mean < b.both.mean);
  });
  return out;
}

SessionProgress session_progress(const TrialRef& ref, MapperMode primary,
                                 const std::vector<LegSetpoint>* recorded) {
  check_trial(ref);
  SessionProgress out;
  out.path = ref.path;
  out.duration_s = ref.trial->duration_s();
  const TrialRun replay = run_online(ref.model, primary, *ref.trial);
  out.live = recorded != nullptr;
  const TrialRun played = out.live ? with_played_setpoints(replay, *recorded) : replay;
  Scorer scorer;
  scorer.add(*ref.model, *ref.trial, played);
  const Summary s = scorer.summary();
  out.cycles = s.cycles_used;
  out.played_cycles = static_cast<int>(played_cycles(*ref.trial, played).size());
  out.hip = s.hip_concurrent;
  out.knee = s.knee_concurrent;
  Scorer base;
  base.add(*ref.model, *ref.trial, run_online(ref.model, MapperMode::kBaseline, *ref.trial));
  const Summary b = base.summary();
  out.baseline_hip = b.hip_concurrent;
  out.baseline_knee = b.knee_concurrent;
  return out;
}

CalibrationCurves calibration_curves(const Session& session) {
  const Model& model = *session.model;
  std::map<std::string, const Trial*> by_hash;
  for (const SessionTrial& st : session.trials) by_hash.emplace(st.ref.sha256, st.ref.trial);
  CalibrationCurves out;
  std::vector<Eigen::Matrix<double, 1, 8>> features;
  for (const InputProvenance& in : model.provenance.inputs) {
    const auto it = by_hash.find(in.sha256);
    if (it == by_hash.end()) return {};
    for (const CycleRecord& rec : extract_cycles(*it->second, model.params, model.rate_bounds, true)) {
      if (rec.span.reject != CycleReject::kNone) continue;
      const Eigen::Index points = model.params.reference.curve_samples;
      if (rec.hip_curve.size() != points || rec.knee_curve.size() != points) return {};
      Eigen::Matrix<double, 1, 8> z;
      z << rec.arm.value.transpose(), rec.leg.value.transpose();
      features.push_back(z);
      out.hip.push_back(rec.hip_curve);
      out.knee.push_back(rec.knee_curve);
    }
  }
  // Same trials read with other options (rate, side) give other cycles: then the curves are not the model's.
  if (features.empty() || static_cast<Eigen::Index>(features.size()) != model.calibration_features.rows())
    return {};
  for (std::size_t i = 0; i < features.size(); ++i)
    if (!features[i].isApprox(model.calibration_features.row(static_cast<Eigen::Index>(i)), 1e-9)) return {};
  return out;
}

}  // namespace rehab::report
