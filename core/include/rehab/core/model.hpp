// Everything calibration learns, and everything the online mapper needs: the model file's content.
//
//   rehab::Model m = rehab::calibration::calibrate(inputs, params).model;
//   rehab::io::save_model(m, "model.yaml");            // versioned YAML, round-trips exactly
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rehab/core/baseline_guard.hpp"
#include "rehab/core/fourier.hpp"
#include "rehab/core/linear_map.hpp"
#include "rehab/core/params.hpp"
#include "rehab/core/rate_filter.hpp"
#include "rehab/core/segmentation.hpp"
#include "rehab/core/trial.hpp"
#include "rehab/core/whole_cycle.hpp"

namespace rehab {

struct LegCurve {
  FourierSeries hip;
  FourierSeries knee;
};

struct InputProvenance {
  std::string path;
  std::string format;
  std::string sha256;
  int cycles_used = 0;
  int cycles_rejected = 0;
};

struct Provenance {
  std::string software_version;
  std::string created_utc;  // ISO 8601
  std::string command;      // the command line that made the model
  std::vector<InputProvenance> inputs;
  // A mirrored (self) calibration: the pair the model was learned from, the opposite of the model's side
  // (calibration::calibrate_mirrored). Empty: learned from the model's own side.
  std::optional<Side> mirrored_from;
};

// How the whole-cycle mode indexes its curve, as calibration chose it (phase.choose_play): by the clock or by
// the arm's estimated phase, whichever played the held-out calibration trials better.
struct WholeCyclePlay {
  bool by_phase = false;
  int folds = 0;  // folds by trial that were scored (0: no choice made, the clock)
  // Played RMSE of the held-out trials, hip and knee samples pooled, for each way (NaN: not measured).
  double cv_clock_deg = std::numeric_limits<double>::quiet_NaN();
  double cv_phase_deg = std::numeric_limits<double>::quiet_NaN();
};

struct Model;

// A population/self blend (issue 15, docs/METHOD.md §11): the model it belongs to is the self fit, `prior`
// the population model; every restored cycle plays (1 - self_weight) * prior's curve + self_weight * self's
// (Fourier coefficients, so the played curve is that blend too). Segmentation, rate bounds and phase lock
// are the self model's: they are the patient's. The weight was chosen by cross-validation over the self
// session (calibration::calibrate_blended); the cv_* figures are its played concurrent RMSE there.
struct ModelBlend {
  double self_weight = 1.0;  // 0: the prior alone; 1: self alone
  std::shared_ptr<const Model> prior;
  std::string prior_path;
  std::string prior_sha256;
  std::string folds;  // "trials" or "cycles": how the session was split for the choice
  int fold_count = 0;
  // Folds whose training part had too few cycles to calibrate: they tell no weight from another and are
  // left out of the cv figures (all of them: every weight ties and the prior's, 0, is kept; figures NaN).
  int folds_unfitted = 0;
  double cv_self_deg = 0.0;   // mean of hip and knee concurrent RMSE, held-out, self alone
  double cv_prior_deg = 0.0;  // ... the prior alone
  double cv_blend_deg = 0.0;  // ... at self_weight
};

struct Model {
  // 2: the phase lock (phase.map, phase.*, amplitude.* parameters) came in; 1 had none of them.
  static constexpr int kFormatVersion = 2;

  Side side = Side::kRightArmLeftLeg;
  double rate_hz = 100.0;
  MethodParams params;
  std::array<RateBounds, kChannelCount> rate_bounds{};
  LinearMap map;

  // k-means over the merged [x; y] calibration vectors.
  Eigen::MatrixXd cluster_centroids;  // k x 8
  std::vector<int> cluster_sizes;
  std::vector<int> representatives;                             // cluster indices chosen as references
  Eigen::Matrix4d reference_vectors = Eigen::Matrix4d::Zero();  // column j = mean y of representative j
  double reference_condition = 0.0;        // 2-norm condition number of reference_vectors
  std::vector<LegCurve> reference_curves;  // one per representative
  LegCurve mean_curve;                     // mean of all calibration cycles: the baseline's curve
  WholeCycleMap whole_cycle;               // arm cycle -> leg Fourier coefficients (whole-cycle mode)
  BaselineGuard baseline_guard;  // the whole-cycle modes' shrink toward mean_curve on unlike arms (off: none)
  Eigen::VectorXd phase_map;     // arm phase portrait progress -> fraction of the cycle (whole-cycle-phase)
  WholeCyclePlay whole_cycle_play;

  double mean_cycle_s = 0.0;
  double std_cycle_s = 0.0;

  // The calibration cycles themselves, for reports: [x y] per row, and the cluster of each.
  Eigen::MatrixXd calibration_features;  // cycles x 8
  std::vector<int> calibration_labels;
  std::array<int, kCycleRejectCount> calibration_rejected{};

  Provenance provenance;

  // Set: this model plays blended with a population prior (ModelBlend). Unset: the model alone.
  std::optional<ModelBlend> blend;
};

// Throws InputError naming the first field that is inconsistent (sizes, non-finite numbers, counts).
void validate(const Model& model);

}  // namespace rehab
