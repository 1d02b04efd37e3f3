#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <regex>

#include "commands.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/model_yaml.hpp"
#include "report_text.hpp"
#include "summary_json.hpp"

namespace rehab::cli {

namespace {

struct Scorers {
  std::map<MapperMode, Scorer> by_mode;
  std::map<MapperMode, Summary> summaries() const {
    std::map<MapperMode, Summary> out;
    for (const auto& [mode, scorer] : by_mode) out.emplace(mode, scorer.summary());
    return out;
  }
};

// Scores `trial` with `model` in every mode into `into`, and returns this trial's own summaries too.
std::map<MapperMode, Summary> score_trial(const std::shared_ptr<const Model>& model, const Trial& trial,
                                          Scorers& into) {
  std::map<MapperMode, Summary> own;
  for (MapperMode mode : all_mapper_modes()) {
    const TrialRun run = run_online(model, mode, trial);
    Scorer single;
    single.add(*model, trial, run);
    own.emplace(mode, single.summary());
    into.by_mode[mode].add(*model, trial, run);
  }
  return own;
}

// A trial with no played sample has no played RMSE (null in the JSON, left out of the per-trial CI).
double played_rmse(const JointError& e) { return e.samples > 0 ? e.rmse_deg : std::nan(""); }

nlohmann::json trial_row(const LoadedTrial& lt, const std::map<MapperMode, Summary>& own) {
  nlohmann::json row = {{"path", lt.path}, {"sha256", lt.sha256}};
  for (const auto& [mode, s] : own) {
    row[std::string(to_string(mode))] = {{"cycles_used", s.cycles_used},
                                         {"hip_rmse_deg", s.hip.rmse_deg},
                                         {"knee_rmse_deg", s.knee.rmse_deg},
                                         {"phase_error_pct_mean", s.phase_error_pct.mean},
                                         {"max_step_hip_deg", s.max_step_hip_deg},
                                         {"max_step_knee_deg", s.max_step_knee_deg},
                                         {"played_hip_rmse_deg", played_rmse(s.hip_concurrent)},
                                         {"played_knee_rmse_deg", played_rmse(s.knee_concurrent)}};
  }
  return row;
}

// Per mode, the per-trial difference of played RMSE against the baseline's on the same trial, with its
// 95 % confidence interval over trials (trials with no played sample are left out).
nlohmann::json played_vs_baseline_per_trial(const nlohmann::json& per_trial, std::ostream& os) {
  nlohmann::json out = nlohmann::json::object();
  const std::string base(to_string(MapperMode::kBaseline));
  os << "\nPer trial, played RMSE of the mode - the baseline's on the same trial, mean [95 % CI] over trials "
        "(deg):\n";
  for (MapperMode mode : all_mapper_modes()) {
    if (mode == MapperMode::kBaseline) continue;
    const std::string name(to_string(mode));
    nlohmann::json entry = nlohmann::json::object();
    os << "  " << name << ":";
    for (const char* joint : {"hip", "knee"}) {
      const std::string key = std::string("played_") + joint + "_rmse_deg";
      std::vector<double> differences;
      for (const nlohmann::json& row : per_trial) {
        if (!row.contains(name) || !row.contains(base)) continue;
        const nlohmann::json& a = row.at(name).at(key);
        const nlohmann::json& b = row.at(base).at(key);
        if (a.is_number() && b.is_number()) differences.push_back(a.get<double>() - b.get<double>());
      }
      const MeanCi ci = mean_ci95(differences);
      auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
      entry[joint] = {{"mean_deg", number(ci.mean)},
                      {"ci95_low_deg", number(ci.low)},
                      {"ci95_high_deg", number(ci.high)},
                      {"trials", ci.count}};
      char text[96];
      if (std::isfinite(ci.low) && std::isfinite(ci.high))
        std::snprintf(text, sizeof text, " %s %+.2f [%+.2f, %+.2f] (%zu trials)", joint, ci.mean, ci.low,
                      ci.high, ci.count);
      else if (std::isfinite(ci.mean))
        std::snprintf(text, sizeof text, " %s %+.2f [n/a] (%zu trial%s: no interval)", joint, ci.mean,
                      ci.count, ci.count == 1 ? "" : "s");
      else
        std::snprintf(text, sizeof text, " %s n/a (no trials)", joint);
      os << text;
    }
    os << "\n";
    out[name] = entry;
  }
  return out;
}

// The leave-one-out fold of every trial: its path, or the first capture of `pattern` in its file name.
std::vector<std::string> group_keys(const std::vector<LoadedTrial>& loaded, const std::string& pattern) {
  std::vector<std::string> keys;
  if (pattern.empty()) {
    for (const auto& lt : loaded) keys.push_back(lt.path);
    return keys;
  }
  std::regex re;
  try {
    re = std::regex(pattern);
  } catch (const std::regex_error& e) {
    throw InputError("--group: '" + pattern + "' is not a valid regular expression: " + e.what());
  }
  require(re.mark_count() >= 1, "--group: '" + pattern + "' needs a capture group ( ) that names the group");
  for (const auto& lt : loaded) {
    const std::string name = std::filesystem::path(lt.path).filename().string();
    std::smatch m;
    require(std::regex_search(name, m, re) && m[1].length() > 0,
            lt.path + ": --group '" + pattern + "' does not match this file name");
    keys.push_back(m[1].str());
  }
  return keys;
}

// The recorded live output of a bag (the mapper's setpoints) against the offline replay of the same arm
// stream in every mode: which mode it equals bit for bit (the model's own first), and its own scores, pooled
// into `pool` (keyed by the mode scored).
nlohmann::json score_recorded_output(const std::shared_ptr<const Model>& model, const LoadedTrial& lt,
                                     MapperMode primary, std::map<MapperMode, Scorer>& pool, bool& equal) {
  const std::vector<LegSetpoint>& played = *lt.recorded_setpoints;
  const LiveOutputMatch match = match_live_output(
      played, primary, [&](MapperMode m) { return run_online(model, m, lt.trial); }, lt.recorded_via_radians);
  const std::optional<MapperMode>& equal_mode = match.equal_mode;
  const std::size_t diff_primary = match.differ_from_primary;
  const MapperMode scored = equal_mode.value_or(primary);
  const TrialRun run = with_played_setpoints(match.replay, played);
  Scorer single;
  single.add(*model, lt.trial, run);
  pool[scored].add(*model, lt.trial, run);
  const Summary s = single.summary();
  std::size_t valid = 0;
  for (const LegSetpoint& p : played) valid += p.valid ? 1 : 0;
  equal = equal_mode.has_value();
  std::cout << "Recorded live output of " << lt.path << ": " << describe_live_output(played, match, primary)
            << "; hip RMSE " << s.hip.rmse_deg << " deg, knee RMSE " << s.knee.rmse_deg << " deg over "
            << s.cycles_used << " cycles\n";
  nlohmann::json j = {{"setpoints", played.size()},
                      {"valid", valid},
                      {"equals_offline_replay", equal},
                      {"differences_from_" + std::string(to_string(primary)), diff_primary},
                      {"mode_scored", std::string(to_string(scored))},
                      {"cycles_used", s.cycles_used},
                      {"hip_rmse_deg", s.hip.rmse_deg},
                      {"knee_rmse_deg", s.knee.rmse_deg},
                      {"phase_error_pct_mean", s.phase_error_pct.mean}};
  j["equal_to_mode"] = equal ? nlohmann::json(std::string(to_string(*equal_mode))) : nlohmann::json(nullptr);
  return j;
}

}  // namespace

void add_evaluate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "evaluate",
      "Replay trials' arm streams through the online mapper, sample by sample, and score Tables I-III");
  auto inputs = std::make_shared<std::vector<std::string>>();
  auto model_path = std::make_shared<std::string>();
  auto json_path = std::make_shared<std::string>();
  auto mode_text = std::make_shared<std::string>();
  auto loo = std::make_shared<bool>(false);
  auto sets = std::make_shared<std::vector<std::string>>();
  auto group = std::make_shared<std::string>();
  auto opts = std::make_shared<InputOptions>();
  cmd->add_option("inputs", *inputs, "Trial files or folders")->required();
  cmd->add_option("--model", *model_path, "Model file from `rehab calibrate`");
  cmd->add_flag("--leave-one-out", *loo,
                "For each trial: calibrate on all the others, score it; pool the figures");
  cmd->add_option("--mode", *mode_text,
                  "Mapping mode whose figures lead (" + mapper_mode_names() + "; default: the model's)");
  cmd->add_option("--json", *json_path, "Write the figures as JSON here");
  auto report_dir = std::make_shared<std::string>();
  cmd->add_option("--report", *report_dir, "Also write an HTML report here (with --model)")
      ->excludes("--leave-one-out");
  cmd->add_option("--set", *sets, "With --leave-one-out: method parameter name=value; repeatable");
  cmd->add_option(
      "--group", *group,
      "With --leave-one-out: leave out a whole group at a time; the group of a file is the first "
      "capture of this regular expression in its name (e.g. 'walk_([a-z]+)_' for the walking style)");
  opts->add_to(*cmd);
  cmd->callback([=] {
    require(*loo != !model_path->empty(), "evaluate: give either --model MODEL or --leave-one-out");
    require(*loo || group->empty(), "evaluate: --group only applies with --leave-one-out");
    require(*loo || sets->empty(),
            "evaluate: --set only applies with --leave-one-out (a model carries its parameters)");
    if (!json_path->empty()) check_output_file(*json_path, "--json");
    const std::vector<LoadedTrial> loaded = load_inputs(*inputs, opts->load_options());
    std::optional<MapperMode> chosen;
    if (!mode_text->empty()) {
      chosen = parse_mapper_mode(*mode_text);
      require(chosen.has_value(), "--mode: '" + *mode_text + "' is not one of " + mapper_mode_names());
    }

    Scorers pooled;
    std::map<MapperMode, Scorer> recorded_pool;  // bags' recorded live outputs, by the mode scored
    int recorded_bags = 0;
    bool all_recorded_equal = true;
    nlohmann::json per_trial = nlohmann::json::array();
    MapperMode primary = chosen.value_or(MapperMode::kPaper);
    if (!*loo) {
      auto model = std::make_shared<const Model>(io::load_model(*model_path));
      require(model->side == loaded.front().trial.side,
              *model_path + ": the model is " + std::string(to_string(model->side)) +
                  " but the inputs were read as " + std::string(to_string(loaded.front().trial.side)) +
                  " (use --side)");
      if (!chosen) primary = model->params.mode;
      for (const auto& lt : loaded) {
        require(std::abs(lt.trial.rate_hz - model->rate_hz) < 1e-9,
                lt.path + ": trial is at " + std::to_string(lt.trial.rate_hz) + " Hz, the model at " +
                    std::to_string(model->rate_hz) + " Hz (use --rate)");
        per_trial.push_back(trial_row(lt, score_trial(model, lt.trial, pooled)));
        if (lt.recorded_setpoints) {
          bool equal = false;
          per_trial.back()["recorded_output"] =
              score_recorded_output(model, lt, model->params.mode, recorded_pool, equal);
          ++recorded_bags;
          all_recorded_equal = all_recorded_equal && equal;
        }
      }
    } else {
      require(loaded.size() >= 2, "evaluate --leave-one-out needs at least 2 trials");
      const MethodParams params = params_from_overrides(*sets);
      if (!chosen) primary = params.mode;
      const std::vector<std::string> keys = group_keys(loaded, *group);
      std::vector<std::string> folds;
      for (const std::string& k : keys)
        if (std::find(folds.begin(), folds.end(), k) == folds.end()) folds.push_back(k);
      require(folds.size() >= 2,
              "evaluate --leave-one-out: the inputs form only one group ('" + folds.front() + "')");
      for (std::size_t f = 0; f < folds.size(); ++f) {
        std::vector<const LoadedTrial*> rest;
        for (std::size_t i = 0; i < loaded.size(); ++i)
          if (keys[i] != folds[f]) rest.push_back(&loaded[i]);
        std::shared_ptr<const Model> model;
        try {
          model = std::make_shared<const Model>(calibrate_trials(rest, params).model);
        } catch (const InputError& e) {
          throw InputError("leave-one-out fold without " + folds[f] + ": " + e.what());
        }
        for (std::size_t i = 0; i < loaded.size(); ++i) {
          if (keys[i] != folds[f]) continue;
          nlohmann::json row = trial_row(loaded[i], score_trial(model, loaded[i].trial, pooled));
          row["fold"] = folds[f];
          per_trial.push_back(row);
        }
        // A terminal gets one updating line; a log gets a plain line every 10 folds and at the end.
        if (isatty(STDERR_FILENO)) {
          std::cerr << "\rleave-one-out: fold " << f + 1 << "/" << folds.size() << std::flush;
        } else if ((f + 1) % 10 == 0 || f + 1 == folds.size()) {
          std::cerr << "leave-one-out: fold " << f + 1 << "/" << folds.size() << "\n";
        }
      }
      if (isatty(STDERR_FILENO)) std::cerr << "\n";
    }
    const auto summaries = pooled.summaries();
    const std::string protocol =
        !*loo ? "fixed-model" : (group->empty() ? "leave-one-trial-out" : "leave-one-group-out");
    std::cout << (*loo ? (group->empty() ? "Leave-one-trial-out over " : "Leave-one-group-out over ")
                       : "Evaluated ")
              << loaded.size() << " trials"
              << (*loo ? (group->empty() ? " (each scored by a model calibrated on the others)"
                                         : " (groups by '" + *group +
                                               "'; each scored by a model calibrated on the other groups)")
                       : " with " + *model_path)
              << "\n";
    print_evaluation(std::cout, summaries, primary);
    const nlohmann::json by_trial = played_vs_baseline_per_trial(per_trial, std::cout);
    if (!json_path->empty()) {
      nlohmann::json j = evaluation_json(summaries, primary);
      j["played_vs_baseline_per_trial"] = by_trial;
      j["protocol"] = protocol;
      if (!group->empty()) j["group"] = *group;
      if (!*loo) j["model"] = *model_path;
      j["per_trial"] = per_trial;
      if (recorded_bags > 0) {
        nlohmann::json rec = {{"bags", recorded_bags}, {"all_equal_offline_replay", all_recorded_equal}};
        for (const auto& [mode, scorer] : recorded_pool)
          rec[std::string(to_string(mode))] = to_json(scorer.summary(), false);
        j["recorded_output"] = rec;
      }
      write_json(j, *json_path);
      std::cout << "Figures written to " << *json_path << "\n";
    }
    if (!report_dir->empty()) write_session_report(*report_dir, "Evaluation", *model_path, loaded, primary);
  });
}

}  // namespace rehab::cli
