// What a report is made of, in memory: the model, the trials, and each trial's run in every mapping mode,
// with the pooled scores. Reports never read files; `rehab report` (and later the DDS recorder) loads
// trials from wherever they come from and hands them over here.
//
//   std::vector<rehab::report::TrialRef> refs = {{path, sha256, &trial, model}, ...};
//   rehab::report::Session s = rehab::report::replay(refs, model, rehab::MapperMode::kPaper, progress);
//   rehab::report::write_report(s, "out/report", progress);            // html.hpp
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "rehab/core/evaluation.hpp"
#include "rehab/core/model.hpp"
#include "rehab/core/paired_difference.hpp"

namespace rehab::report {

// One trial as the report sees it; the Trial is owned by the caller and must outlive the Session.
struct TrialRef {
  std::string path;
  std::string sha256;
  const Trial* trial = nullptr;
  std::shared_ptr<const Model> model;  // the model that runs it (each fold's own under leave-one-out)
};

struct SessionTrial {
  TrialRef ref;
  std::map<MapperMode, TrialRun> runs;  // every mode of all_mapper_modes()
};

struct Session {
  std::string title;     // "Calibration", "Evaluation", ...
  std::string protocol;  // how the scores were obtained, in words (in-sample, leave-one-out, ...)
  std::shared_ptr<const Model> model;  // the model the report summarises (features, references, T, b)
  std::string model_path;              // where that model is stored; empty when it is not
  std::vector<SessionTrial> trials;
  std::map<MapperMode, Summary> summaries;  // pooled over all trials, per mode
  MapperMode primary = MapperMode::kPaper;  // the mode that leads the tables
  std::string command;                      // the command line that made the report
  std::string created_utc;
  // Per session bag with the mapper's recorded setpoints: how they compare with the offline replay.
  std::vector<std::string> live_outputs;
  // For a self (mirrored) or blend model: the population model its curves are shown beside (`rehab report
  // --population`; else a blend's own prior is used) and where it is stored. Null: none given.
  std::shared_ptr<const Model> population;
  std::string population_path;
};

// Progress of long work: on a terminal one line that updates in place; otherwise a plain line every
// `every` steps and at the last one, so logs stay short.
class Progress final {
 public:
  Progress() = default;  // silent
  Progress(std::ostream& os, bool terminal, std::size_t every = 10)
      : os_(&os), terminal_(terminal), every_(every) {}
  void step(const std::string& what, std::size_t done, std::size_t total) const;

 private:
  std::ostream* os_ = nullptr;
  bool terminal_ = false;
  std::size_t every_ = 10;
};

// Replays every trial through the online mapper in every mode and scores them, pooled per mode.
// Throws InputError naming the trial when it has no model or its rate/side differs from its model's.
Session replay(const std::vector<TrialRef>& trials, std::shared_ptr<const Model> summarised,
               MapperMode primary, const Progress& progress = {});

// The trial figures 1, 4 and 5 show: the one with most scored cycles in the primary mode (first on ties).
const SessionTrial& featured_trial(const Session& session);

// Table I per cycle: y' - y = (T x + b) - y for every cycle the primary mode scored (rows), computed the way
// Scorer does (the real leg's smoothed extremes in the arm cycle, the trial's own model).
std::vector<Eigen::Vector4d> table1_residuals(const Session& session);

// A mode against the baseline, cycle by cycle on the played error (rehab::played_cycles): mode - baseline
// per cycle played in both, with a 95 % bootstrap interval over trials (five or more) or cycles.
struct ModeRanking {
  MapperMode mode = MapperMode::kPaper;
  PairedDifference hip, knee;
  PairedDifference both;  // of (hip + knee) / 2: the order of the ranking
};
// Every mode but the baseline, best (most negative mean of `both`) first; modes without pairs last. Empty
// when the session has no baseline run.
std::vector<ModeRanking> rank_against_baseline(const Session& session);

// One session of a patient as the progress page shows it (`rehab report --sessions`).
struct SafetyCounts {
  std::uint64_t messages = 0;         // rt/rehab/actuator/safety messages in the recording
  std::uint64_t stops = 0;            // protective stops latched during it (the counter's rise)
  std::uint64_t clamped_periods = 0;  // control periods with a joint clamped to the soft limits
  std::uint64_t limited_periods = 0;  // ... with a joint limited by the motion envelope's dynamics
};
struct SessionProgress {
  std::string path;
  std::int64_t started_ns = 0;  // Unix time of the recording's start; 0 when unknown (a trial file)
  int cycles = 0;               // cycles the leading mode scored (Table II)
  int played_cycles = 0;        // closed arm cycles played whole (the played error's cycles)
  double duration_s = 0.0;
  JointError hip, knee;                    // played error of what the patient got (see `live`)
  JointError baseline_hip, baseline_knee;  // the baseline's, replayed, for reference
  bool live = false;  // hip/knee from the recorded live output (else the offline replay, leading mode)
  std::optional<SafetyCounts> safety;  // when the bag recorded rt/rehab/actuator/safety
};
// Replays the trial in the leading mode and the baseline; scores the recorded setpoints instead of the
// leading mode's replay when there are some.
SessionProgress session_progress(const TrialRef& trial, MapperMode primary,
                                 const std::vector<LegSetpoint>* recorded);

// The calibration cycles' time-normalised hip and knee curves, when the session holds the model's
// calibration trials (matched by SHA-256): recomputed and checked against model.calibration_features.
// Empty when they are not all there or do not reproduce the stored features.
struct CalibrationCurves {
  std::vector<Eigen::VectorXd> hip, knee;  // one per calibration cycle, in model.calibration_labels order
};
CalibrationCurves calibration_curves(const Session& session);

}  // namespace rehab::report
