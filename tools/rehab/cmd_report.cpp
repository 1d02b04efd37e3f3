// `rehab report`, and the one call behind `calibrate --report` and `evaluate --report`: load (or take) the
// trials, replay them in every mode, hand the in-memory session to rehab::report.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include "commands.hpp"
#include "paired_scores.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab/report/html.hpp"
#ifdef REHAB_HAVE_DDS
#include "rehab/bag/bag.hpp"
#include "rehab/bag/rig_bag.hpp"
#endif

namespace rehab::cli {

namespace {

// In words, for the page: whether the scores are in-sample, judged by the trials' hashes.
std::string protocol_of(const Model& model, const std::vector<LoadedTrial>& loaded) {
  std::set<std::string> calibration;
  for (const InputProvenance& in : model.provenance.inputs) calibration.insert(in.sha256);
  std::size_t seen = 0;
  for (const LoadedTrial& lt : loaded) seen += calibration.count(lt.sha256);
  if (seen == loaded.size()) return "fixed model, in-sample (the model was calibrated on these trials)";
  if (seen == 0) return "fixed model, out of sample (the model was calibrated on other trials)";
  return "fixed model, partly in-sample (" + std::to_string(seen) + " of " + std::to_string(loaded.size()) +
         " trials were calibration trials)";
}

// The model's own calibration inputs, when no session is named: they must still be there, unchanged.
std::vector<std::string> calibration_inputs(const Model& model, const std::string& model_path) {
  std::vector<std::string> paths;
  for (const InputProvenance& in : model.provenance.inputs) paths.push_back(in.path);
  require(!paths.empty(), model_path + ": the model lists no calibration inputs; name the session's trials");
  return paths;
}

#ifdef REHAB_HAVE_DDS
// A bag's rt/rehab/actuator/safety counters over the recording; nullopt when it did not record that topic.
std::optional<report::SafetyCounts> safety_counts(const bag::BagReader& reader) {
  const bag::TopicInfo* topic = reader.topic("/rehab/actuator/safety");
  if (topic == nullptr || topic->message_count == 0) return std::nullopt;
  report::SafetyCounts c;
  std::uint64_t first_stops = 0, last_stops = 0;
  std::set<std::uint64_t> clamped, limited;  // periods: a message sent at once on a change repeats one
  for (const bag::Message& m : reader.messages()) {
    if (m.topic_id != topic->id) continue;
    const auto msg =
        bag::from_cdr<rehab_msgs::msg::ActuatorSafetyPubSubType, rehab_msgs::msg::ActuatorSafety>(
            m.data,
            reader.info().db_file + ": /rehab/actuator/safety message " + std::to_string(c.messages + 1));
    if (c.messages == 0) first_stops = msg.stops();
    last_stops = msg.stops();
    for (std::uint8_t bits : msg.limited()) {
      if (bits & 1u) clamped.insert(msg.period());
      if (bits & 2u) limited.insert(msg.period());
    }
    ++c.messages;
  }
  require(last_stops >= first_stops,
          reader.info().db_file +
              ": /rehab/actuator/safety: the stop counter falls during the recording "
              "(two actuator bridges in one bag?)");
  c.stops = last_stops - first_stops;
  c.clamped_periods = clamped.size();
  c.limited_periods = limited.size();
  return c;
}
#endif

// `rehab report --sessions`: one row and one point per session, in time order when every start is known.
void write_progress_report(const std::string& dir, std::shared_ptr<const Model> model,
                           const std::string& model_path, const std::vector<LoadedTrial>& loaded,
                           MapperMode primary) {
  report::ProgressReport r;
  r.title = std::to_string(loaded.size()) + " sessions";
  r.model_path = model_path;
  r.command = invocation();
  r.created_utc = io::utc_now_iso8601();
  r.primary = primary;
  for (const LoadedTrial& lt : loaded) {
    const report::TrialRef ref{lt.path, lt.sha256, &lt.trial, model};
    report::SessionProgress p =
        report::session_progress(ref, primary, lt.recorded_setpoints ? &*lt.recorded_setpoints : nullptr);
#ifdef REHAB_HAVE_DDS
    if (bag::is_bag_dir(lt.path)) {
      const bag::BagReader reader(lt.path);
      p.started_ns = reader.info().starting_time_ns;
      p.safety = safety_counts(reader);
    }
#endif
    r.sessions.push_back(std::move(p));
    std::cerr << "report: session " << r.sessions.size() << "/" << loaded.size() << "\n";
  }
  const bool all_dated = std::all_of(r.sessions.begin(), r.sessions.end(),
                                     [](const report::SessionProgress& p) { return p.started_ns != 0; });
  if (all_dated)
    std::stable_sort(r.sessions.begin(), r.sessions.end(),
                     [](const auto& a, const auto& b) { return a.started_ns < b.started_ns; });
  const report::ReportFiles files = report::write_progress_report(r, dir);
  std::cout << "Progress report written to " << files.index_html << " (" << r.sessions.size() << " sessions"
            << (all_dated ? ", in time order" : ", in the order given") << ")\n";
}

// `rehab report --compare MODEL... FILES`: the values up to the first one that is not a model file (.yaml or
// .yml) are the models; the rest are trials, as if named before --compare.
std::pair<std::vector<std::string>, std::vector<std::string>> split_compare(
    const std::vector<std::string>& values) {
  std::vector<std::string> models, trials;
  for (const std::string& v : values) {
    std::string ext = std::filesystem::path(v).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    ((ext == ".yaml" || ext == ".yml") && trials.empty() ? models : trials).push_back(v);
  }
  return {models, trials};
}

// The models' labels: their kind ("population", "self", "blend"), numbered when two share one.
std::vector<std::string> compare_labels(const std::vector<std::shared_ptr<const Model>>& models) {
  std::vector<std::string> kinds, labels;
  for (const auto& m : models) kinds.push_back(report::model_kind(*m));
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    const auto same = std::count(kinds.begin(), kinds.end(), kinds[i]);
    const auto before = std::count(kinds.begin(), kinds.begin() + static_cast<std::ptrdiff_t>(i), kinds[i]);
    labels.push_back(same > 1 ? kinds[i] + " " + std::to_string(before + 1) : kinds[i]);
  }
  return labels;
}

// Every model, and every model's baseline, on the same cycles of the same trials (CommonCycles), each model
// in its mode (or `chosen`); scored with PairedScores, per model against its baseline and per pair.
void write_comparison(const std::string& dir, const std::vector<std::string>& paths,
                      const std::optional<MapperMode>& chosen, const std::vector<LoadedTrial>& loaded) {
  const std::size_t n = paths.size();
  std::vector<std::shared_ptr<const Model>> models;
  std::vector<MapperMode> modes;
  for (const std::string& path : paths) {
    models.push_back(std::make_shared<const Model>(io::load_model(path)));
    require_model_fits(*models.back(), path, loaded);
    modes.push_back(chosen.value_or(models.back()->params.mode));
  }
  const std::vector<std::string> labels = compare_labels(models);
  std::vector<PairedScores> vs_baseline(n);
  std::map<std::pair<std::size_t, std::size_t>, PairedScores> pairs;
  // runs[t][m]: trial t, model m in its mode; runs[t][n + m]: model m's baseline.
  std::vector<std::vector<TrialRun>> runs(loaded.size());
  report::ModelComparison c;
  c.command = invocation();
  c.created_utc = io::utc_now_iso8601();
  std::size_t featured = 0, featured_cycles = 0;
  for (std::size_t t = 0; t < loaded.size(); ++t) {
    const Trial& trial = loaded[t].trial;
    for (std::size_t m = 0; m < n; ++m) runs[t].push_back(run_online(models[m], modes[m], trial));
    for (std::size_t m = 0; m < n; ++m)
      runs[t].push_back(run_online(models[m], MapperMode::kBaseline, trial));
    std::vector<const TrialRun*> all;
    for (const TrialRun& r : runs[t]) all.push_back(&r);
    const CommonCycles common(trial, all);
    for (std::size_t a = 0; a < n; ++a) {
      vs_baseline[a].add(t, loaded[t].path, common.paired(runs[t][a], runs[t][n + a]));
      for (std::size_t b = a + 1; b < n; ++b)
        pairs[{a, b}].add(t, loaded[t].path, common.paired(runs[t][a], runs[t][b]));
    }
    c.trial_paths.push_back(loaded[t].path);
    c.cycles += common.size();
    if (common.size() > featured_cycles) {
      featured = t;
      featured_cycles = common.size();
    }
    std::cerr << "report: compared on trial " << t + 1 << "/" << loaded.size() << "\n";
  }
  require(c.cycles > 0, "report --compare: no arm cycle was played whole by every model and baseline in " +
                            std::to_string(loaded.size()) + " trials: nothing to compare");
  for (std::size_t m = 0; m < n; ++m) {
    const PairedScores::Figures f = vs_baseline[m].pooled();
    c.models.push_back({labels[m], paths[m], models[m], modes[m], f.a_hip_deg, f.a_knee_deg, f.b_hip_deg,
                        f.b_knee_deg, f.hip, f.knee});
  }
  std::cout << "Compared on " << loaded.size() << " trials, " << c.cycles
            << " cycles every model and baseline played whole:\n";
  for (const report::ComparedModel& m : c.models)
    std::cout << "  " << m.label << " = " << m.path << " (" << to_string(m.mode) << "; "
              << report::model_origin(*m.model) << ")\n";
  for (const auto& [ab, scores] : pairs) {
    const PairedScores::Figures f = scores.pooled();
    const std::string& a = labels[ab.first];
    const std::string& b = labels[ab.second];
    c.pairs.push_back({ab.first, ab.second, f.hip, f.knee, verdict_text(f.hip.verdict, a, b),
                       verdict_text(f.knee.verdict, a, b)});
    print_paired(std::cout, a, b, f);
  }
  c.featured = &loaded[featured].trial;
  c.featured_path = loaded[featured].path;
  for (std::size_t m = 0; m < n; ++m) c.featured_runs.push_back(&runs[featured][m]);
  const report::ReportFiles files = report::write_comparison_report(c, dir);
  std::cout << "Comparison written to " << files.index_html << " (" << files.figures.size() << " figure)\n";
}

}  // namespace

void write_session_report(const std::string& dir, const std::string& title,
                          std::shared_ptr<const Model> model, const std::string& model_path,
                          const std::vector<LoadedTrial>& loaded, std::optional<MapperMode> primary,
                          const Population& population) {
  const report::Progress progress(std::cerr, isatty(STDERR_FILENO) != 0);
  std::vector<report::TrialRef> refs;
  for (const LoadedTrial& lt : loaded) refs.push_back({lt.path, lt.sha256, &lt.trial, model});
  report::Session session = report::replay(refs, model, primary.value_or(model->params.mode), progress);
  session.title = title;
  session.protocol = protocol_of(*model, loaded);
  session.model_path = model_path;
  session.command = invocation();
  session.created_utc = io::utc_now_iso8601();
  session.population = population.model;
  session.population_path = population.path;
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    if (!loaded[i].recorded_setpoints) continue;
    const auto& runs = session.trials[i].runs;
    const LiveOutputMatch match = match_live_output(
        *loaded[i].recorded_setpoints, session.primary, [&](MapperMode m) { return runs.at(m); },
        loaded[i].recorded_via_radians);
    session.live_outputs.push_back(
        loaded[i].path + ": " + describe_live_output(*loaded[i].recorded_setpoints, match, session.primary));
  }
  const report::ReportFiles files = report::write_report(session, dir, progress);
  std::cout << "Report written to " << files.index_html << " (" << files.figures.size() << " figures)\n";
}

void write_session_report(const std::string& dir, const std::string& title, const std::string& model_path,
                          const std::vector<LoadedTrial>& loaded, std::optional<MapperMode> primary) {
  write_session_report(dir, title, std::make_shared<const Model>(io::load_model(model_path)), model_path,
                       loaded, primary);
}

namespace {

// --population MODEL: the population model a self or blend model is shown beside.
Population load_population(const std::string& path, const Model& model, const std::string& model_path) {
  const std::string kind = report::model_kind(model);
  require(kind != "population", "--population " + path + ": " + model_path +
                                    " is a population model itself; --population applies to a self "
                                    "(calibrate --mirror) or blend (--mirror --prior) model");
  Population p{std::make_shared<const Model>(io::load_model(path)), path};
  require(p.model->side == model.side, "--population " + path + ": the model is for " +
                                           std::string(to_string(p.model->side)) + ", " + model_path +
                                           " for " + std::string(to_string(model.side)) + " (another side)");
  require(!p.model->provenance.mirrored_from,
          "--population " + path + ": is a self (mirrored) model, not a population model");
  return p;
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "report", "Write an HTML report with the paper's figures and Tables I-III for a model and a session");
  auto model_path = std::make_shared<std::string>();
  auto population_path = std::make_shared<std::string>();
  auto compare = std::make_shared<std::vector<std::string>>();
  auto sessions = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto mode_text = std::make_shared<std::string>();
  auto opts = std::make_shared<InputOptions>();
  auto progress = std::make_shared<bool>(false);
  cmd->add_option("--model", *model_path, "Model file from `rehab calibrate`");
  cmd->add_flag("--sessions", *progress,
                "The inputs are several sessions of one patient (bags, or trial files): write the progress "
                "page over them (played error, cycles, stops, clamps per session) instead");
  cmd->add_option("--population", *population_path,
                  "With a self or blend --model: the population model to show its curves beside (default: a "
                  "blend's own prior)")
      ->excludes("--sessions");
  cmd->add_option("--compare", *compare,
                  "Model files (.yaml), two or more, then the trials: the comparison page of the models on "
                  "the same cycles (played error beside each baseline, paired differences, played curves)")
      ->expected(2, -1)
      ->excludes("--model")
      ->excludes("--sessions")
      ->excludes("--population");
  cmd->add_option("sessions", *sessions, "Trial files or folders (default: the model's calibration trials)");
  cmd->add_option("-o,--output", *out, "Folder for index.html, the PNG figures and the tables")->required();
  cmd->add_option("--mode", *mode_text, "Mapping mode that leads the tables (default: the model's)");
  opts->add_to(*cmd);
  cmd->callback([=] {
    require(!model_path->empty() || !compare->empty(), "report: give --model MODEL, or --compare MODEL...");
    check_output_folder(*out, "-o");
    std::optional<MapperMode> primary;
    if (!mode_text->empty()) {
      primary = parse_mapper_mode(*mode_text);
      require(primary.has_value(), "--mode: '" + *mode_text + "' is not one of " + mapper_mode_names());
    }
    if (!compare->empty()) {
      auto [models, trials] = split_compare(*compare);
      trials.insert(trials.begin(), sessions->begin(), sessions->end());
      require(models.size() >= 2, "--compare: name two or more model files (.yaml) before the trials");
      require(!trials.empty(), "--compare: name the trials to compare the models on (e.g. the next walk)");
      write_comparison(*out, models, primary, load_inputs(trials, opts->load_options()));
      return;
    }
    auto model = std::make_shared<const Model>(io::load_model(*model_path));
    const Population population =
        population_path->empty() ? Population{} : load_population(*population_path, *model, *model_path);
    if (*progress) {
      require(!sessions->empty(), "--sessions: name the sessions (bags or trial files) to follow");
      write_progress_report(*out, model, *model_path, load_inputs(*sessions, opts->load_options()),
                            primary.value_or(model->params.mode));
      return;
    }
    const std::vector<std::string> inputs =
        sessions->empty() ? calibration_inputs(*model, *model_path) : *sessions;
    // A mirrored model's own calibration inputs hold the other pair: replayed as that pair, in-sample.
    const bool own_mirrored_inputs = sessions->empty() && model->provenance.mirrored_from.has_value();
    std::vector<LoadedTrial> loaded = own_mirrored_inputs ? load_other_pair(inputs, opts->load_options())
                                                          : load_inputs(inputs, opts->load_options());
    if (own_mirrored_inputs)
      for (LoadedTrial& lt : loaded) lt.trial.side = model->side;
    write_session_report(*out, sessions->empty() ? "Calibration trials" : "Session", model, *model_path,
                         loaded, primary, population);
  });
}

}  // namespace rehab::cli
