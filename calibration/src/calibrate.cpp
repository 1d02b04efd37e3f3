#include "rehab/calibration/calibrate.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>

#include "rehab/core/baseline_guard.hpp"
#include "rehab/core/cycles.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/core/folds.hpp"
#include "rehab/core/kmeans.hpp"
#include "rehab/core/phase_estimator.hpp"
#include "rehab/core/whole_cycle.hpp"

namespace rehab::calibration {

namespace {

// Calibrates on `trials` split into whole_cycle.cv_folds folds by trial (trial i in fold i mod folds, at most
// one fold per trial) and plays each held-out trial with its fold's model both ways; the lower pooled
// played RMSE wins, a tie keeps the clock. Folds whose rest is too small to calibrate are not scored.
// The phase play's max_speed and follow_s are chosen by the same folds, on a fixed grid ({1.5, 2} x {0.05,
// 0.1, 0.2} and the requested pair, which a tie keeps); `phase` gets the pair chosen.
WholeCyclePlay choose_whole_cycle_play(const std::vector<Trial>& trials, const MethodParams& params,
                                       PhaseParams& phase);

double condition_of(const Eigen::Matrix4d& m) {
  const Eigen::Vector4d sv = Eigen::JacobiSVD<Eigen::Matrix4d>(m).singularValues();
  return sv[3] > 0.0 ? sv[0] / sv[3] : std::numeric_limits<double>::infinity();
}

// Visits every `count`-subset of `items` in lexicographic order.
template <typename F>
void for_each_subset(const std::vector<int>& items, int count, F&& visit) {
  std::vector<int> idx(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) idx[i] = i;
  const int n = static_cast<int>(items.size());
  while (true) {
    std::vector<int> subset(idx.size());
    for (std::size_t i = 0; i < idx.size(); ++i) subset[i] = items[idx[i]];
    visit(subset);
    int i = count - 1;
    while (i >= 0 && idx[i] == n - count + i) --i;
    if (i < 0) return;
    ++idx[i];
    for (int j = i + 1; j < count; ++j) idx[j] = idx[j - 1] + 1;
  }
}

std::array<RateBounds, kChannelCount> learn_bounds(const std::vector<Trial>& trials,
                                                   const RateFilterParams& p) {
  std::array<RateBounds, kChannelCount> bounds;
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    std::vector<double> pool;
    for (const Trial& t : trials) {
      const auto r = backward_rates(t.angles_deg[c], t.rate_hz);
      pool.insert(pool.end(), r.begin(), r.end());
    }
    bounds[c] = learn_rate_bounds(pool, p);
  }
  return bounds;
}

Eigen::VectorXd mean_of(const std::vector<const Eigen::VectorXd*>& curves) {
  Eigen::VectorXd m = Eigen::VectorXd::Zero(curves.front()->size());
  for (const auto* c : curves) m += *c;
  return m / static_cast<double>(curves.size());
}

// The whole-cycle map's targets (hip and knee Fourier coefficients) and inputs of one form, a row per cycle.
Eigen::MatrixXd whole_cycle_targets(const std::vector<CycleRecord>& used, int leg_order) {
  Eigen::MatrixXd targets(static_cast<Eigen::Index>(used.size()), 2 * (2 * leg_order + 1));
  for (Eigen::Index i = 0; i < targets.rows(); ++i)
    targets.row(i) << FourierSeries::fit(used[i].hip_curve, leg_order).coefficients().transpose(),
        FourierSeries::fit(used[i].knee_curve, leg_order).coefficients().transpose();
  return targets;
}

Eigen::MatrixXd whole_cycle_design(const std::vector<CycleRecord>& used, int arm_order,
                                   bool range_normalised) {
  Eigen::MatrixXd inputs(static_cast<Eigen::Index>(used.size()),
                         whole_cycle_input_count(arm_order, range_normalised));
  for (Eigen::Index i = 0; i < inputs.rows(); ++i) {
    const CycleRecord& c = used[i];
    inputs.row(i) =
        whole_cycle_inputs(c.shoulder_curve, c.elbow_curve, c.span.duration(), arm_order, range_normalised)
            .transpose();
  }
  return inputs;
}

WholeCycleMap fit_whole_cycle_map(const std::vector<CycleRecord>& used, const std::vector<int>& trial_of_used,
                                  const MethodParams& params) {
  const int arm_order = params.whole_cycle.arm_fourier_order;
  const Eigen::MatrixXd targets = whole_cycle_targets(used, params.reference.fourier_order);
  // Both input forms, raw and range-normalised; the one with the lower cross-validated error is kept.
  WholeCycleMap best;
  for (bool range_normalised : {false, true}) {
    const Eigen::MatrixXd inputs = whole_cycle_design(used, arm_order, range_normalised);
    WholeCycleMap map = fit_whole_cycle(inputs, targets, trial_of_used, params.whole_cycle.cv_folds,
                                        arm_order, params.whole_cycle.max_neighbours);
    map.range_normalised = range_normalised;
    if (best.empty() || map.cv_rmse_deg < best.cv_rmse_deg) best = std::move(map);
  }
  return best;
}

// Replays the arm phase lock over a trial as the online mapper runs it (resync at every boundary, normalised
// by the last accepted cycle) and adds, for every sample of an accepted cycle that follows an accepted one,
// its portrait progress and the fraction of the cycle elapsed.
void learn_phase_map(const Trial& trial, const std::vector<CycleRecord>& cycles, const Model& model,
                     PhaseMapLearner& learner) {
  // A cycle whose leg has a gap is still an accepted arm cycle for the mapper, which never sees the leg.
  const auto arm_accepted = [](const CycleRecord& c) {
    return c.span.reject == CycleReject::kNone || c.span.reject == CycleReject::kLegGap;
  };
  const auto first = std::find_if(cycles.begin(), cycles.end(), arm_accepted);
  if (first == cycles.end()) return;
  const auto masks = usable_masks(trial, model.rate_bounds, model.params.rate_filter);
  ArmPhaseLock lock(model.params.phase, first->arm.value[0], first->arm.value[1], first->span.duration());
  const auto& shoulder = trial.angle(Channel::kShoulder);
  std::size_t next = 0;
  bool previous_accepted = false;
  const CycleRecord* open = nullptr;  // the accepted cycle the current sample lies in, if it follows one
  for (std::size_t i = 0; i < trial.size(); ++i) {
    lock.push(trial.time_s[i], shoulder[i], masks[0][i] != 0);
    for (; next < cycles.size() && cycles[next].span.end == i; ++next) {
      const CycleRecord& c = cycles[next];
      const bool accepted = arm_accepted(c);
      if (accepted)
        lock.resync(c.arm.value[0], c.arm.value[1], c.span.duration());
      else
        lock.resync();
      previous_accepted = accepted;
    }
    if (open && i >= open->span.end) open = nullptr;
    if (!open && previous_accepted) {
      for (std::size_t k = next; k < cycles.size(); ++k) {
        if (cycles[k].span.begin > i) break;
        if (cycles[k].span.begin == i && arm_accepted(cycles[k])) open = &cycles[k];
      }
    }
    if (open) {
      const double n = static_cast<double>(open->span.end - open->span.begin);
      learner.add(lock.estimate(), static_cast<double>(i - open->span.begin) / n);
    }
  }
}

}  // namespace

std::vector<int> select_representatives(const Eigen::MatrixXd& leg_means, const std::vector<int>& sizes,
                                        const ReferenceParams& params, double* condition) {
  const int count = params.count;
  const int k = static_cast<int>(leg_means.rows());
  require(leg_means.cols() == count,
          "reference selection: cluster leg means must have " + std::to_string(count) + " columns");
  require(k >= count, "reference selection: " + std::to_string(k) + " clusters, at least " +
                          std::to_string(count) + " are needed for the reference vectors");
  std::vector<int> candidates;
  for (int c = 0; c < k; ++c)
    if (sizes[c] >= params.min_cluster_size) candidates.push_back(c);
  if (static_cast<int>(candidates.size()) < count) {
    candidates.clear();  // too few large clusters: any non-empty cluster may serve
    for (int c = 0; c < k; ++c)
      if (sizes[c] >= 1) candidates.push_back(c);
  }
  require(static_cast<int>(candidates.size()) >= count,
          "reference selection: fewer than " + std::to_string(count) + " non-empty clusters");
  std::vector<int> best;
  double best_cond = std::numeric_limits<double>::infinity();
  int best_members = -1;
  for_each_subset(candidates, count, [&](const std::vector<int>& subset) {
    Eigen::Matrix4d m;
    int members = 0;
    for (int j = 0; j < count; ++j) {
      m.col(j) = leg_means.row(subset[j]).transpose();
      members += sizes[subset[j]];
    }
    const double cond = condition_of(m);
    if (cond < best_cond || (cond == best_cond && members > best_members)) {
      best = subset;
      best_cond = cond;
      best_members = members;
    }
  });
  require(std::isfinite(best_cond) && best_cond < 1e12,
          "reference selection: every choice of reference vectors is singular (condition " +
              std::to_string(best_cond) + "); the calibration cycles are too alike");
  if (condition) *condition = best_cond;
  return best;
}

std::vector<std::string> source_keys(const std::vector<Trial>& trials) {
  // Each name's folders, outermost first (the file name itself dropped).
  std::vector<std::vector<std::string>> folders;
  for (const Trial& t : trials) {
    std::vector<std::string> parts;
    std::size_t begin = 0;
    for (std::size_t end; (end = t.name.find_first_of("/\\", begin)) != std::string::npos; begin = end + 1)
      parts.push_back(t.name.substr(begin, end - begin));
    folders.push_back(std::move(parts));
  }
  std::size_t shared = folders.empty() ? 0 : folders.front().size();
  for (const auto& f : folders) {
    std::size_t n = 0;
    while (n < shared && n < f.size() && f[n] == folders.front()[n]) ++n;
    shared = n;
  }
  std::vector<std::string> keys;
  for (const auto& f : folders) keys.push_back(f.size() > shared ? f[shared] : std::string());
  return keys;
}

Result calibrate(const std::vector<Trial>& trials, const MethodParams& params) {
  validate(params);
  require(!trials.empty(), "calibration: no trials given");
  for (const Trial& t : trials) {
    validate(t);
    require(t.side == trials.front().side,
            "calibration: trial '" + t.name + "' is " + std::string(to_string(t.side)) + " but '" +
                trials.front().name + "' is " + std::string(to_string(trials.front().side)));
    require(std::abs(t.rate_hz - trials.front().rate_hz) < 1e-9,
            "calibration: trial '" + t.name + "' is at " + std::to_string(t.rate_hz) + " Hz but '" +
                trials.front().name + "' is at " + std::to_string(trials.front().rate_hz) + " Hz");
  }

  Result result;
  Model& model = result.model;
  model.side = trials.front().side;
  model.rate_hz = trials.front().rate_hz;
  model.params = params;
  model.rate_bounds = learn_bounds(trials, params.rate_filter);

  std::vector<CycleRecord> used;
  std::vector<int> trial_of_used;  // cross-validation folds never split a trial
  PhaseMapLearner phase_map;
  for (const Trial& t : trials) {
    TrialSummary ts;
    ts.name = t.name;
    std::size_t wiggles = 0;
    std::vector<CycleRecord> records =
        extract_cycles(t, params, model.rate_bounds, /*with_leg=*/true, &wiggles);
    learn_phase_map(t, records, model, phase_map);
    for (CycleRecord& rec : records) {
      if (rec.span.reject == CycleReject::kNone) {
        ++ts.cycles_used;
        used.push_back(std::move(rec));
        trial_of_used.push_back(static_cast<int>(result.trials.size()));
      } else {
        ++ts.rejected[static_cast<std::size_t>(rec.span.reject)];
      }
    }
    ts.rejected[static_cast<std::size_t>(CycleReject::kTooShort)] += static_cast<int>(wiggles);
    for (std::size_t c = 0; c < kCycleRejectCount; ++c) model.calibration_rejected[c] += ts.rejected[c];
    result.trials.push_back(ts);
  }

  const auto m = static_cast<Eigen::Index>(used.size());
  if (m < params.calibration.min_cycles) {
    std::string per_trial;
    for (std::size_t i = 0; i < result.trials.size() && i < 12; ++i) {
      const TrialSummary& ts = result.trials[i];
      per_trial += "; " + ts.name + ": " + std::to_string(ts.cycles_used) + " used";
      for (std::size_t r = 1; r < kCycleRejectCount; ++r)
        if (ts.rejected[r] > 0)
          per_trial += ", " + std::to_string(ts.rejected[r]) + " " +
                       std::string(to_string(static_cast<CycleReject>(r)));
      per_trial += " (" + std::to_string(trials[i].duration_s()).substr(0, 4) + " s)";
    }
    if (result.trials.size() > 12) per_trial += "; ...";
    throw InputError("calibration: " + std::to_string(m) + " usable cycles in " +
                     std::to_string(trials.size()) + " trials, at least " +
                     std::to_string(params.calibration.min_cycles) + " are needed" + per_trial);
  }
  Eigen::MatrixXd X(m, 4), Y(m, 4);
  std::vector<double> durations;
  for (Eigen::Index i = 0; i < m; ++i) {
    X.row(i) = used[i].arm.value.transpose();
    Y.row(i) = used[i].leg.value.transpose();
    durations.push_back(used[i].span.duration());
  }
  model.map = fit_linear_map(X, Y, params.calibration.min_cycles);

  Eigen::MatrixXd Z(m, 8);
  Z << X, Y;
  const KMeansResult km = kmeans(Z, params.kmeans);
  if (!km.warning.empty()) result.warnings.push_back(km.warning);
  model.cluster_centroids = km.centroids;
  model.cluster_sizes = km.sizes;
  model.calibration_features = Z;
  model.calibration_labels = km.labels;

  // A centroid's leg half is the mean y of its members: the paper's reference vector ybar.
  const Eigen::MatrixXd leg_means = km.centroids.rightCols(4);
  model.representatives =
      select_representatives(leg_means, km.sizes, params.reference, &model.reference_condition);
  const int order = params.reference.fourier_order;
  for (std::size_t j = 0; j < model.representatives.size(); ++j) {
    const int cluster = model.representatives[j];
    model.reference_vectors.col(static_cast<Eigen::Index>(j)) = leg_means.row(cluster).transpose();
    std::vector<const Eigen::VectorXd*> hips, knees;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (km.labels[i] != cluster) continue;
      hips.push_back(&used[i].hip_curve);
      knees.push_back(&used[i].knee_curve);
    }
    model.reference_curves.push_back(
        LegCurve{FourierSeries::fit(mean_of(hips), order), FourierSeries::fit(mean_of(knees), order)});
  }
  std::vector<const Eigen::VectorXd*> all_hips, all_knees;
  for (const auto& rec : used) {
    all_hips.push_back(&rec.hip_curve);
    all_knees.push_back(&rec.knee_curve);
  }
  model.mean_curve =
      LegCurve{FourierSeries::fit(mean_of(all_hips), order), FourierSeries::fit(mean_of(all_knees), order)};

  model.whole_cycle = fit_whole_cycle_map(used, trial_of_used, params);
  // The unlike-walker guard, by cross-validation over these cycles only (held out by trial, by walker and,
  // with two sources or more, by source).
  std::vector<int> walker_of_used, source_of_used;
  {
    std::map<std::string, int> walker_ids, source_ids;
    const auto id = [](std::map<std::string, int>& ids, const std::string& key) {
      return ids.emplace(key, static_cast<int>(ids.size())).first->second;
    };
    const std::vector<std::string> sources = source_keys(trials);
    for (int t : trial_of_used) {
      const auto i = static_cast<std::size_t>(t);
      walker_of_used.push_back(id(walker_ids, walker_key(trials[i].name)));
      source_of_used.push_back(id(source_ids, sources[i]));
    }
  }
  if (params.whole_cycle.baseline_guard == 1)
    model.baseline_guard = fit_baseline_guard(
        whole_cycle_design(used, model.whole_cycle.arm_order, model.whole_cycle.range_normalised),
        whole_cycle_targets(used, params.reference.fourier_order), trial_of_used, walker_of_used,
        GuardFit{params.whole_cycle.cv_folds, model.whole_cycle.arm_order, params.whole_cycle.max_neighbours,
                 params.whole_cycle.neighbour_fallback == 1},
        source_of_used, choice_of(model.whole_cycle));
  model.phase_map = phase_map.map();
  // Clock- or phase-indexed play of the whole-cycle mode, by the played error of held-out trials.
  if (params.phase.choose_play == 1)
    model.whole_cycle_play = choose_whole_cycle_play(trials, params, model.params.phase);

  double sum = 0.0, ss = 0.0;
  for (double d : durations) sum += d;
  model.mean_cycle_s = sum / static_cast<double>(durations.size());
  for (double d : durations) ss += (d - model.mean_cycle_s) * (d - model.mean_cycle_s);
  model.std_cycle_s = durations.size() > 1 ? std::sqrt(ss / static_cast<double>(durations.size() - 1)) : 0.0;
  if (model.reference_condition > 100.0) {
    result.warnings.push_back("reference vectors are ill-conditioned (condition " +
                              std::to_string(model.reference_condition) +
                              "): paper-mode weights amplify feature noise");
  }
  return result;
}

Result calibrate_mirrored(const std::vector<Trial>& other_pair, const MethodParams& params) {
  require(!other_pair.empty(), "calibration: no trials given");
  // The pair's angles are used unchanged: flexion is positive forward on both sides (docs/ANGLES.md), so
  // the other arm's swing and the healthy leg's are already in the driven side's conventions. Only the
  // label changes; calibrate() still checks that every trial holds the same pair.
  const Side learned_from = other_pair.front().side;
  std::vector<Trial> relabelled = other_pair;
  for (Trial& t : relabelled) {
    require(t.side == learned_from, "calibration: trial '" + t.name + "' is " +
                                        std::string(to_string(t.side)) + " but '" + other_pair.front().name +
                                        "' is " + std::string(to_string(learned_from)));
    t.side = opposite(learned_from);
  }
  Result r = calibrate(relabelled, params);
  r.model.provenance.mirrored_from = learned_from;
  return r;
}

namespace {

// The played error of the held-out trials a Scorer was given, as the mapper plays them: every valid
// setpoint at t against the leg at t (what `rehab evaluate` calls concurrent), hip and knee samples pooled;
// NaN with no sample.
double played_rmse(const Scorer& scorer) {
  const Summary s = scorer.summary();
  const auto n_hip = static_cast<double>(s.hip_concurrent.samples);
  const auto n_knee = static_cast<double>(s.knee_concurrent.samples);
  if (n_hip + n_knee == 0.0) return std::nan("");
  return std::sqrt((s.hip_concurrent.rmse_deg * s.hip_concurrent.rmse_deg * n_hip +
                    s.knee_concurrent.rmse_deg * s.knee_concurrent.rmse_deg * n_knee) /
                   (n_hip + n_knee));
}

void add_played(const std::shared_ptr<const Model>& model, MapperMode mode, const Trial& trial,
                Scorer& scorer) {
  scorer.add(*model, trial, run_online(model, mode, trial));
}

WholeCyclePlay choose_whole_cycle_play(const std::vector<Trial>& trials, const MethodParams& params,
                                       PhaseParams& phase) {
  WholeCyclePlay play;
  phase = params.phase;
  const std::size_t folds =
      std::min<std::size_t>(static_cast<std::size_t>(params.whole_cycle.cv_folds), trials.size());
  if (folds < 2) return play;  // one trial: nothing to hold out
  MethodParams inner = params;
  inner.phase.choose_play = 0;  // the folds' models play by the clock; each way is run explicitly below
  inner.mode = MapperMode::kWholeCycle;
  // The phase play's bounds, on a fixed grid; the requested ones first, so that a tie keeps them.
  std::vector<PhaseParams> candidates{params.phase};
  for (const double speed : {1.5, 2.0})
    for (const double follow : {0.05, 0.1, 0.2}) {
      PhaseParams c = params.phase;
      c.max_speed = speed;
      c.follow_s = follow;
      if (c.max_speed != params.phase.max_speed || c.follow_s != params.phase.follow_s)
        candidates.push_back(c);
    }
  Scorer clock_scorer;
  std::vector<Scorer> phase_scorers(candidates.size());
  const std::vector<int> fold_of = round_robin_folds(item_keys(trials.size()), static_cast<int>(folds));
  for (std::size_t f = 0; f < folds; ++f) {
    std::vector<Trial> train;
    std::vector<const Trial*> held_out;
    for (std::size_t i = 0; i < trials.size(); ++i)
      if (fold_of[i] != static_cast<int>(f))
        train.push_back(trials[i]);
      else
        held_out.push_back(&trials[i]);
    Model fold;
    try {
      fold = calibrate(train, inner).model;
    } catch (const InputError&) {
      continue;  // too few usable cycles without this fold's trials: the fold cannot be scored
    }
    const auto clock = std::make_shared<const Model>(fold);
    for (const Trial* t : held_out) add_played(clock, MapperMode::kWholeCycle, *t, clock_scorer);
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      fold.params.phase = candidates[c];
      fold.params.phase.choose_play = 0;
      const auto by_phase = std::make_shared<const Model>(fold);
      for (const Trial* t : held_out)
        add_played(by_phase, MapperMode::kWholeCyclePhase, *t, phase_scorers[c]);
    }
    ++play.folds;
  }
  std::vector<double> by_phase(candidates.size());
  for (std::size_t c = 0; c < candidates.size(); ++c) by_phase[c] = played_rmse(phase_scorers[c]);
  const double by_clock = played_rmse(clock_scorer);
  if (!std::isfinite(by_clock) || !std::isfinite(by_phase[0])) {
    play.folds = 0;
    return play;
  }
  play.cv_clock_deg = by_clock;
  std::size_t best = 0;
  for (std::size_t c = 1; c < candidates.size(); ++c)
    if (by_phase[c] < by_phase[best]) best = c;
  phase = candidates[best];
  play.cv_phase_deg = by_phase[best];
  play.by_phase = play.cv_phase_deg < play.cv_clock_deg;  // a tie keeps the clock
  return play;
}

}  // namespace

}  // namespace rehab::calibration
