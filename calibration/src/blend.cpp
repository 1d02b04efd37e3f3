#include "rehab/calibration/blend.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/core/folds.hpp"

namespace rehab::calibration {

namespace {

struct Fold {
  std::vector<Trial> train;
  Trial held_out;
  std::string name;
};

// Samples [begin, end) of a trial as a trial of its own, time from 0.
Trial slice(const Trial& t, std::size_t begin, std::size_t end, const std::string& name) {
  Trial s;
  s.name = name;
  s.source_format = t.source_format;
  s.side = t.side;
  s.rate_hz = t.rate_hz;
  s.start_time_s = t.start_time_s + t.time_s[begin];
  for (std::size_t i = begin; i < end; ++i) s.time_s.push_back(t.time_s[i] - t.time_s[begin]);
  for (std::size_t c = 0; c < kChannelCount; ++c)
    s.angles_deg[c].assign(t.angles_deg[c].begin() + static_cast<long>(begin),
                           t.angles_deg[c].begin() + static_cast<long>(end));
  const double t0 = t.time_s[begin], t1 = t.time_s[end - 1];
  for (double f : t.foot_strikes_s)
    if (f >= t0 && f <= t1) s.foot_strikes_s.push_back(f - t0);
  for (double f : t.foot_offs_s)
    if (f >= t0 && f <= t1) s.foot_offs_s.push_back(f - t0);
  return s;
}

// Leave-one-out over the trials or, with one trial, over `cycle_folds` pieces of it.
std::vector<Fold> make_folds(const std::vector<Trial>& trials, int cycle_folds, std::string* kind) {
  std::vector<Trial> items;
  std::vector<std::string> names;
  if (trials.size() >= 2) {
    *kind = "trials";
    items = trials;
    for (const Trial& t : trials) names.push_back("trial '" + t.name + "' held out");
  } else {
    *kind = "cycles";
    require(cycle_folds >= 2, "blend: cycle folds must be >= 2");
    const Trial& t = trials.front();
    const std::size_t n = t.size();
    for (int k = 0; k < cycle_folds; ++k) {
      const std::size_t b = n * static_cast<std::size_t>(k) / static_cast<std::size_t>(cycle_folds);
      const std::size_t e = n * static_cast<std::size_t>(k + 1) / static_cast<std::size_t>(cycle_folds);
      require(e - b >= 2, "blend: trial '" + t.name + "' is too short to cut into " +
                              std::to_string(cycle_folds) + " cycle folds");
      items.push_back(slice(t, b, e, t.name + " [piece " + std::to_string(k + 1) + "]"));
      names.push_back("piece " + std::to_string(k + 1) + " of " + std::to_string(cycle_folds) + " of '" +
                      t.name + "' held out");
    }
  }
  const std::vector<int> fold_of = round_robin_folds(item_keys(items.size()), static_cast<int>(items.size()));
  std::vector<Fold> folds;
  for (std::size_t k = 0; k < items.size(); ++k) {
    Fold f;
    f.held_out = items[k];
    f.name = names[k];
    for (std::size_t j = 0; j < items.size(); ++j)
      if (fold_of[j] != fold_of[k]) f.train.push_back(items[j]);
    folds.push_back(std::move(f));
  }
  return folds;
}

double score_of(const Summary& s) { return 0.5 * (s.hip_concurrent.rmse_deg + s.knee_concurrent.rmse_deg); }

}  // namespace

SelfCrossValidation cross_validate_self(const std::vector<Trial>& other_pair, const MethodParams& params,
                                        MapperMode mode, int cycle_folds) {
  require(!other_pair.empty(), "self cross-validation: no trials given");
  SelfCrossValidation cv;
  const std::vector<Fold> folds = make_folds(other_pair, cycle_folds, &cv.folds);
  cv.fold_count = static_cast<int>(folds.size());
  Scorer scorer;
  for (const Fold& f : folds) {
    std::shared_ptr<const Model> self;
    try {
      self = std::make_shared<const Model>(calibrate_mirrored(f.train, params).model);
    } catch (const InputError& e) {
      ++cv.folds_unfitted;
      cv.warnings.push_back("self cross-validation: fold with " + f.name +
                            " left out, its training part cannot be calibrated: " + e.what());
      continue;
    }
    Trial played = f.held_out;
    played.side = self->side;
    scorer.add(*self, played, run_online(self, mode, played));
  }
  const Summary s = scorer.summary();
  const bool scored = cv.folds_unfitted < cv.fold_count;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  cv.cycles_scored = s.cycles_used;
  cv.hip_concurrent_rmse_deg = scored ? s.hip_concurrent.rmse_deg : nan;
  cv.knee_concurrent_rmse_deg = scored ? s.knee_concurrent.rmse_deg : nan;
  return cv;
}

Result calibrate_blended(const std::vector<Trial>& other_pair, std::shared_ptr<const Model> prior,
                         const MethodParams& params, MapperMode mode, int cycle_folds) {
  require(!other_pair.empty(), "blend: no trials given");
  require(prior != nullptr, "blend: no prior model given");
  const Side driven = opposite(other_pair.front().side);
  require(prior->side == driven, "blend: the prior is a model for " + std::string(to_string(prior->side)) +
                                     ", the self model is for " + std::string(to_string(driven)) +
                                     " (calibrate the prior with --side " + std::string(to_string(driven)) +
                                     ")");
  require(!prior->blend, "blend: the prior is itself a blend; give a population model");
  require(prior->params.reference.fourier_order == params.reference.fourier_order &&
              prior->params.reference.curve_samples == params.reference.curve_samples,
          "blend: the prior's reference.fourier_order / curve_samples (" +
              std::to_string(prior->params.reference.fourier_order) + ", " +
              std::to_string(prior->params.reference.curve_samples) + ") differ from these params' (" +
              std::to_string(params.reference.fourier_order) + ", " +
              std::to_string(params.reference.curve_samples) + ")");

  // The whole session first: its errors (sides, rates, too few cycles) are the input's, not a fold's.
  Result r = calibrate_mirrored(other_pair, params);
  std::string kind;
  const std::vector<Fold> folds = make_folds(other_pair, cycle_folds, &kind);
  std::array<Scorer, kBlendWeightSteps + 1> scorers;
  int unfitted = 0;
  for (const Fold& f : folds) {
    Model self;
    try {
      self = calibrate_mirrored(f.train, params).model;
    } catch (const InputError& e) {
      // Too few cycles without this fold: there is no self model to weigh against the prior here. The
      // fold would add the same samples to every weight's score, so it is left out, and said so.
      ++unfitted;
      r.warnings.push_back("blend: cross-validation fold with " + f.name +
                           " left out, its training part cannot be calibrated: " + e.what());
      continue;
    }
    Trial played = f.held_out;  // the held-out pair, played as the driven side the model is for
    played.side = driven;
    for (int s = 0; s <= kBlendWeightSteps; ++s) {
      auto m = std::make_shared<Model>(self);
      m->blend = ModelBlend{};
      m->blend->self_weight = static_cast<double>(s) / kBlendWeightSteps;
      m->blend->prior = prior;
      const TrialRun run = run_online(m, mode, played);
      scorers[static_cast<std::size_t>(s)].add(*m, played, run);
    }
  }
  std::array<double, kBlendWeightSteps + 1> score{};
  int best = 0;
  for (int s = 0; s <= kBlendWeightSteps; ++s) {
    score[static_cast<std::size_t>(s)] = score_of(scorers[static_cast<std::size_t>(s)].summary());
    // Strictly lower only: a tie (or no score at all: every fold unfitted) keeps the lower self weight.
    if (score[static_cast<std::size_t>(s)] < score[static_cast<std::size_t>(best)] - 1e-12) best = s;
  }
  if (!std::isfinite(score.front()))
    r.warnings.push_back("blend: no held-out fold could be scored (" + std::to_string(unfitted) + " of " +
                         std::to_string(folds.size()) +
                         " folds too small to calibrate): the self weight stays 0, the prior alone");

  ModelBlend b;
  b.self_weight = static_cast<double>(best) / kBlendWeightSteps;
  b.prior = std::move(prior);
  b.folds = kind;
  b.fold_count = static_cast<int>(folds.size());
  b.folds_unfitted = unfitted;
  b.cv_prior_deg = score.front();
  b.cv_self_deg = score.back();
  b.cv_blend_deg = score[static_cast<std::size_t>(best)];
  r.model.blend = std::move(b);
  return r;
}

}  // namespace rehab::calibration
