#include <iostream>
#include <optional>

#include "commands.hpp"
#include "rehab/calibration/blend.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/leg_range.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#ifdef REHAB_HAVE_DDS
#include "rehab/safety/joint_limits.hpp"
#endif
#include "rehab/version.hpp"
#include "report_text.hpp"

namespace rehab::cli {

MethodParams params_from_overrides(const std::vector<std::string>& overrides) {
  MethodParams p;
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    require(eq != std::string::npos && eq > 0, "--set: '" + o + "' is not name=value");
    set_param(p, o.substr(0, eq), o.substr(eq + 1));
  }
  validate(p);
  return p;
}

Prior load_prior(const std::string& path) {
  Prior p;
  p.model = std::make_shared<const Model>(io::load_model(path));  // its errors name the file and field
  p.path = path;
  p.sha256 = io::sha256_file(path);
  return p;
}

calibration::Result calibrate_trials(const std::vector<const LoadedTrial*>& loaded,
                                     const MethodParams& params, bool mirrored, const Prior* prior) {
  std::vector<Trial> trials;
  trials.reserve(loaded.size());
  for (const LoadedTrial* lt : loaded) trials.push_back(lt->trial);
  require(!prior || mirrored, "--prior: a prior is blended with a self (--mirror) calibration only");
  calibration::Result r;
  if (prior) {
    try {
      r = calibration::calibrate_blended(trials, prior->model, params, params.mode);
    } catch (const InputError& e) {
      throw InputError("--prior " + prior->path + ": " + e.what());
    }
    r.model.blend->prior_path = prior->path;
    r.model.blend->prior_sha256 = prior->sha256;
  } else {
    r = mirrored ? calibration::calibrate_mirrored(trials, params) : calibration::calibrate(trials, params);
  }
  Provenance& p = r.model.provenance;
  p.software_version = kSoftwareVersion;
  p.created_utc = io::utc_now_iso8601();
  p.command = invocation();
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    InputProvenance in;
    in.path = loaded[i]->path;
    in.format = loaded[i]->trial.source_format;
    in.sha256 = loaded[i]->sha256;
    in.cycles_used = r.trials[i].cycles_used;
    for (int n : r.trials[i].rejected) in.cycles_rejected += n;
    p.inputs.push_back(in);
  }
  return r;
}

void add_calibrate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate",
                                 "Fit the model (rate bounds, y = T x + b, references) on healthy walking");
  auto inputs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  auto opts = std::make_shared<InputOptions>();
  cmd->add_option("inputs", *inputs, "Trial files or folders")->required();
  cmd->add_option("-o,--output", *out, "Model file to write (YAML)")->required();
  auto report_dir = std::make_shared<std::string>();
  cmd->add_option("--report", *report_dir,
                  "Also write an HTML report (figures, Tables I-III) into this folder");
  cmd->add_option("--set", *sets,
                  "Override a method parameter, name=value (e.g. kmeans.clusters=5); repeatable");
  auto mirror = std::make_shared<bool>(false);
  cmd->add_flag(
      "--mirror", *mirror,
      "Self calibration: learn from the pair opposite to --side (the patient's other arm and healthy "
      "leg) and write the model for --side; docs/METHOD.md says when not to");
  auto prior_path = std::make_shared<std::string>();
  cmd->add_option("--prior", *prior_path,
                  "With --mirror: a population model for --side to blend with the self fit; the blend "
                  "weight is chosen by cross-validation over these trials (docs/METHOD.md §11)");
  opts->add_to(*cmd);
  cmd->callback([=] {
    check_output_file(*out, "-o");
    const MethodParams params = params_from_overrides(*sets);
    const io::LoadOptions load_options = opts->load_options();
    std::vector<LoadedTrial> loaded =
        *mirror ? load_other_pair(*inputs, load_options) : load_inputs(*inputs, load_options);
    std::vector<const LoadedTrial*> refs;
    for (const auto& lt : loaded) refs.push_back(&lt);
    require(prior_path->empty() || *mirror, "--prior needs --mirror: the blend is of a self calibration");
    const std::optional<Prior> prior =
        prior_path->empty() ? std::nullopt : std::optional<Prior>(load_prior(*prior_path));
    const calibration::Result r = calibrate_trials(refs, params, *mirror, prior ? &*prior : nullptr);
    ensure_parent_dir(*out);
    io::save_model(r.model, *out);

    std::cout << "Calibrated on " << loaded.size() << " trials, " << r.model.map.cycles << " cycles ("
              << to_string(r.model.side) << ", " << r.model.rate_hz << " Hz"
              << (r.model.provenance.mirrored_from
                      ? ", mirrored: learned from " + limbs_of(*r.model.provenance.mirrored_from)
                      : std::string())
              << ")\n";
    if (const auto& b = r.model.blend)
      std::cout << "Blend with the prior " << b->prior_path << ": self weight " << b->self_weight
                << ", prior weight " << 1.0 - b->self_weight << " (cross-validated over " << b->fold_count
                << " folds by " << b->folds << ", " << b->folds_unfitted
                << " too small to calibrate; held-out concurrent RMSE, mean of hip and knee: self "
                << b->cv_self_deg << " deg, prior " << b->cv_prior_deg << " deg, blend " << b->cv_blend_deg
                << " deg)\n";
    for (const auto& t : r.trials) {
      int rejected = 0;
      for (int n : t.rejected) rejected += n;
      if (t.cycles_used == 0 || rejected > 0) {
        std::cout << "  " << t.name << ": " << t.cycles_used << " cycles used, " << rejected << " rejected";
        for (std::size_t why = 1; why < kCycleRejectCount; ++why)
          if (t.rejected[why] > 0)
            std::cout << " " << to_string(static_cast<CycleReject>(why)) << "=" << t.rejected[why];
        if (t.cycles_used == 0 && rejected == 0)
          std::cout << " (no complete arm cycle after the segmenter's warm-up)";
        std::cout << "\n";
      }
    }
    for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
#ifdef REHAB_HAVE_DDS
    // The rig's mapper (mode: the model's own) refuses a model whose leg curves can leave the actuator's
    // position limits; say so now, while the data are at hand. A warning: the model may be meant elsewhere.
    const std::string limits_file = std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml";
    const safety::JointLimitSet l = safety::load_joint_limits(limits_file);
    const std::string why = leg_range_refusal(
        r.model, r.model.params.mode, {l[safety::kHip].min_position_deg, l[safety::kHip].max_position_deg},
        {l[safety::kKnee].min_position_deg, l[safety::kKnee].max_position_deg});
    if (!why.empty())
      std::cerr << "warning: rehab-mapper would refuse this model with the rig's limits: " << why << " ("
                << limits_file << ")\n";
#endif
    print_model_summary(std::cout, r.model);
    print_table1(std::cout, r.model.map.residual_mean, r.model.map.residual_std,
                 "Table I  - residuals y - (T x + b) of the least-squares fit");
    std::cout << "Model written to " << *out << "\n";
    // The report replays the calibration trials in-sample: the mirrored pair, as the model's side.
    for (LoadedTrial& lt : loaded) lt.trial.side = r.model.side;
    if (!report_dir->empty())
      write_session_report(*report_dir, "Calibration", std::make_shared<const Model>(r.model), *out, loaded,
                           {});
  });
}

}  // namespace rehab::cli
