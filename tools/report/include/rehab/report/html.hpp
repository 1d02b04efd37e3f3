// The report on disk: DIR/index.html (self-contained: relative image paths, no scripts, no network, print
// CSS), the PNG figures it shows, and Tables I-III (plus the model summary) as CSV and Markdown.
//
//   rehab::report::write_report(session, "out/demo");   // -> out/demo/index.html
//   rehab::report::write_comparison_report(comparison, "out/compare");  // models side by side (--compare)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rehab/report/session.hpp"

namespace rehab::report {

// A table as text cells, the one form the HTML, CSV and Markdown writers share.
struct Table {
  std::string id;     // file stem: "table2" -> table2.csv
  std::string title;  // "Table II - error of lower-limb restoration"
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string note;  // shown under the table
};

// The played error (first), Tables I-III beside the paper's values and the baseline, the model summary,
// the per-trial figures.
std::vector<Table> report_tables(const Session& session);
// One sentence per non-baseline mode, best first (rank_against_baseline): on which joints its played error
// is lower or higher than the baseline's by the 95 % interval of the per-cycle paired difference, and where
// there are too few cycles to rank. kind: "good" (lower on both joints), "bad" (higher on one), "open".
struct Verdict {
  std::string text;
  std::string kind;
};
std::vector<Verdict> baseline_verdicts(const Session& session);

// What a model is, in a word: "population" (calibrated on the driving side's own pair), "self" (mirrored
// from the patient's healthy pair) or "blend" (self mixed with a population prior).
std::string model_kind(const Model& model);
// One line on where a model comes from: "self: mirrored from the left-arm-right-leg pair of 3 trials" ...
std::string model_origin(const Model& model);
// For a self or blend model: which model the rig plays when it loads this file and why, from the
// cross-validated figures the file carries (the blend's weight choice), first; then where the self model
// was learned (the mirrored limbs, the trials) and the population it is shown beside. Empty for a
// population model. kind as baseline_verdicts'.
std::vector<Verdict> rig_choice(const Model& model, const Model* population,
                                const std::string& population_path);

std::string to_csv(const Table& table);       // RFC 4180 quoting
std::string to_markdown(const Table& table);  // GitHub pipe table with its title

struct ReportFiles {
  std::string index_html;
  std::vector<std::string> figures;  // PNG paths written
  std::vector<std::string> tables;   // CSV and Markdown paths written
};

// Creates DIR and writes everything. A figure that cannot be drawn (e.g. no scored cycle) is named on the
// page with the reason instead of an image. Throws InputError naming the path when a file cannot be written.
ReportFiles write_report(const Session& session, const std::string& dir, const Progress& progress = {});

// The progress page of one patient over several sessions (`rehab report --sessions`): DIR/index.html with
// the progress figure and a table (per session: start, cycles, played error against the baseline's,
// protective stops, clamped periods), also as progress.csv. Sessions are shown in the order given.
struct ProgressReport {
  std::string title;
  std::string model_path;
  std::string command;
  std::string created_utc;
  MapperMode primary = MapperMode::kPaper;
  std::vector<SessionProgress> sessions;
};
ReportFiles write_progress_report(const ProgressReport& report, const std::string& dir);

// The comparison of several models (population, self, blend) on the same cycles of new walks
// (`rehab report --compare`): DIR/index.html with per model the played RMSE beside its own baseline's, the
// paired per-cycle differences between the models with 95 % intervals, and the played curves against the
// measured leg; compare_models.csv and compare_pairs.csv. The figures come scored (cli::PairedScores).
struct ComparedModel {
  std::string label;  // "population", "self", "blend" (made unique by the caller)
  std::string path;
  std::shared_ptr<const Model> model;
  MapperMode mode = MapperMode::kPaper;
  double hip_deg = 0.0, knee_deg = 0.0;                    // played RMSE on the common cycles
  double baseline_hip_deg = 0.0, baseline_knee_deg = 0.0;  // its baseline's (its mean curve in phase)
  PairedDifference hip_vs_baseline, knee_vs_baseline;      // model - its baseline, per cycle
};
struct ComparedPair {
  std::size_t a = 0, b = 0;               // indices into ModelComparison::models
  PairedDifference hip, knee;             // a - b, per cycle
  std::string hip_verdict, knee_verdict;  // "self is lower", "the trials cannot tell", ...
};
struct ModelComparison {
  std::string command;
  std::string created_utc;
  std::vector<std::string> trial_paths;
  std::size_t cycles = 0;  // arm cycles every model (and every baseline) played whole
  std::vector<ComparedModel> models;
  std::vector<ComparedPair> pairs;
  // The figure: one trial, and each model's run on it in `models` order.
  const Trial* featured = nullptr;
  std::string featured_path;
  std::vector<const TrialRun*> featured_runs;
};
ReportFiles write_comparison_report(const ModelComparison& comparison, const std::string& dir);
// "2026-12-16 22:58:55 UTC" for Unix nanoseconds; "n/a" for 0.
std::string utc_text(std::int64_t unix_ns);

}  // namespace rehab::report
