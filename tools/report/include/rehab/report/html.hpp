// The report on disk: DIR/index.html (self-contained: relative image paths, no scripts, no network, print
// CSS), the PNG figures it shows, and Tables I-III (plus the model summary) as CSV and Markdown.
//
//   rehab::report::write_report(session, "out/demo");   // -> out/demo/index.html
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
// "2026-12-16 22:58:55 UTC" for Unix nanoseconds; "n/a" for 0.
std::string utc_text(std::int64_t unix_ns);

}  // namespace rehab::report
