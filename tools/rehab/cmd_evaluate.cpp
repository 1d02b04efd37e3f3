#include <unistd.h>

#include <iostream>
#include <map>

#include "commands.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/model_yaml.hpp"
#include "report_text.hpp"
#include "summary_json.hpp"

namespace rehab::cli {

namespace {

constexpr MapperMode kAllModes[] = {MapperMode::kPaper, MapperMode::kBaseline};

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
  for (MapperMode mode : kAllModes) {
    const TrialRun run = run_online(model, mode, trial);
    Scorer single;
    single.add(*model, trial, run);
    own.emplace(mode, single.summary());
    into.by_mode[mode].add(*model, trial, run);
  }
  return own;
}

nlohmann::json trial_row(const LoadedTrial& lt, const std::map<MapperMode, Summary>& own) {
  nlohmann::json row = {{"path", lt.path}, {"sha256", lt.sha256}};
  for (const auto& [mode, s] : own) {
    row[std::string(to_string(mode))] = {{"cycles_used", s.cycles_used},
                                         {"hip_rmse_deg", s.hip.rmse_deg},
                                         {"knee_rmse_deg", s.knee.rmse_deg},
                                         {"phase_error_pct_mean", s.phase_error_pct.mean}};
  }
  return row;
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
  auto opts = std::make_shared<InputOptions>();
  cmd->add_option("inputs", *inputs, "Trial files or folders")->required();
  cmd->add_option("--model", *model_path, "Model file from `rehab calibrate`");
  cmd->add_flag("--leave-one-out", *loo,
                "For each trial: calibrate on all the others, score it; pool the figures");
  cmd->add_option("--mode", *mode_text,
                  "Mapping mode whose figures lead: paper or baseline (default: the model's)");
  cmd->add_option("--json", *json_path, "Write the figures as JSON here");
  cmd->add_option("--set", *sets, "With --leave-one-out: method parameter name=value; repeatable");
  opts->add_to(*cmd);
  cmd->callback([=] {
    require(*loo != !model_path->empty(), "evaluate: give either --model MODEL or --leave-one-out");
    require(*loo || sets->empty(),
            "evaluate: --set only applies with --leave-one-out (a model carries its parameters)");
    const std::vector<LoadedTrial> loaded = load_inputs(*inputs, opts->load_options());
    std::optional<MapperMode> chosen;
    if (!mode_text->empty()) {
      chosen = parse_mapper_mode(*mode_text);
      require(chosen.has_value(), "--mode: '" + *mode_text + "' is not one of paper, baseline");
    }

    Scorers pooled;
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
      }
    } else {
      require(loaded.size() >= 2, "evaluate --leave-one-out needs at least 2 trials");
      const MethodParams params = params_from_overrides(*sets);
      if (!chosen) primary = params.mode;
      for (std::size_t held = 0; held < loaded.size(); ++held) {
        std::vector<const LoadedTrial*> rest;
        for (std::size_t i = 0; i < loaded.size(); ++i)
          if (i != held) rest.push_back(&loaded[i]);
        std::shared_ptr<const Model> model;
        try {
          model = std::make_shared<const Model>(calibrate_trials(rest, params).model);
        } catch (const InputError& e) {
          throw InputError("leave-one-out fold without " + loaded[held].path + ": " + e.what());
        }
        per_trial.push_back(trial_row(loaded[held], score_trial(model, loaded[held].trial, pooled)));
        // A terminal gets one updating line; a log gets a plain line every 10 folds and at the end.
        if (isatty(STDERR_FILENO)) {
          std::cerr << "\rleave-one-out: fold " << held + 1 << "/" << loaded.size() << std::flush;
        } else if ((held + 1) % 10 == 0 || held + 1 == loaded.size()) {
          std::cerr << "leave-one-out: fold " << held + 1 << "/" << loaded.size() << "\n";
        }
      }
      if (isatty(STDERR_FILENO)) std::cerr << "\n";
    }
    const auto summaries = pooled.summaries();
    std::cout << (*loo ? "Leave-one-trial-out over " : "Evaluated ") << loaded.size() << " trials"
              << (*loo ? " (each scored by a model calibrated on the others)" : " with " + *model_path)
              << "\n";
    print_evaluation(std::cout, summaries, primary);
    if (!json_path->empty()) {
      nlohmann::json j = evaluation_json(summaries, primary);
      j["protocol"] = *loo ? "leave-one-trial-out" : "fixed-model";
      if (!*loo) j["model"] = *model_path;
      j["per_trial"] = per_trial;
      write_json(j, *json_path);
      std::cout << "Figures written to " << *json_path << "\n";
    }
  });
}

}  // namespace rehab::cli
