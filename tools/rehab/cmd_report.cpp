// `rehab report`, and the one call behind `calibrate --report` and `evaluate --report`: load (or take) the
// trials, replay them in every mode, hand the in-memory session to rehab::report.
#include <unistd.h>

#include <algorithm>
#include <iostream>
#include <set>

#include "commands.hpp"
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

}  // namespace

void write_session_report(const std::string& dir, const std::string& title,
                          std::shared_ptr<const Model> model, const std::string& model_path,
                          const std::vector<LoadedTrial>& loaded, std::optional<MapperMode> primary) {
  const report::Progress progress(std::cerr, isatty(STDERR_FILENO) != 0);
  std::vector<report::TrialRef> refs;
  for (const LoadedTrial& lt : loaded) refs.push_back({lt.path, lt.sha256, &lt.trial, model});
  report::Session session = report::replay(refs, model, primary.value_or(model->params.mode), progress);
  session.title = title;
  session.protocol = protocol_of(*model, loaded);
  session.model_path = model_path;
  session.command = invocation();
  session.created_utc = io::utc_now_iso8601();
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

void add_report_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "report", "Write an HTML report with the paper's figures and Tables I-III for a model and a session");
  auto model_path = std::make_shared<std::string>();
  auto sessions = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto mode_text = std::make_shared<std::string>();
  auto opts = std::make_shared<InputOptions>();
  auto progress = std::make_shared<bool>(false);
  cmd->add_option("--model", *model_path, "Model file from `rehab calibrate`")->required();
  cmd->add_flag("--sessions", *progress,
                "The inputs are several sessions of one patient (bags, or trial files): write the progress "
                "page over them (played error, cycles, stops, clamps per session) instead");
  cmd->add_option("sessions", *sessions, "Trial files or folders (default: the model's calibration trials)");
  cmd->add_option("-o,--output", *out, "Folder for index.html, the PNG figures and the tables")->required();
  cmd->add_option("--mode", *mode_text, "Mapping mode that leads the tables (default: the model's)");
  opts->add_to(*cmd);
  cmd->callback([=] {
    check_output_folder(*out, "-o");
    std::optional<MapperMode> primary;
    if (!mode_text->empty()) {
      primary = parse_mapper_mode(*mode_text);
      require(primary.has_value(), "--mode: '" + *mode_text + "' is not one of " + mapper_mode_names());
    }
    auto model = std::make_shared<const Model>(io::load_model(*model_path));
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
                         loaded, primary);
  });
}

}  // namespace rehab::cli
