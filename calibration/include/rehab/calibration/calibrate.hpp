// Calibration: from healthy walking trials to a model (rate bounds, y = T x + b, k-means references).
//
//   std::vector<rehab::Trial> trials = ...;   // loaded with rehab::io::load_trial
//   rehab::calibration::Result r = rehab::calibration::calibrate(trials, rehab::MethodParams{});
//   print(r.model.map.T, r.model.map.residual_std);    // Table I
//
// Pure: no files, no clock. The caller fills model.provenance (paths, hashes, date, command).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rehab/core/model.hpp"

namespace rehab::calibration {

struct TrialSummary {
  std::string name;
  int cycles_used = 0;
  std::array<int, kCycleRejectCount> rejected{};
};

struct Result {
  Model model;
  std::vector<TrialSummary> trials;
  std::vector<std::string> warnings;  // e.g. k reduced for lack of cycles
};

// Throws InputError when the trials disagree on side or rate, or when there are too few usable cycles.
Result calibrate(const std::vector<Trial>& trials, const MethodParams& params);

// Self calibration (issue 15, docs/METHOD.md "Self calibration"): `other_pair` holds the patient's other
// arm and healthy leg (e.g. the left arm and the right leg for a right-arm-left-leg rig), read with their
// own side in the flexion-positive conventions of docs/ANGLES.md, which are the same for both sides. The
// coupling is learned from them as they are, every part of the model (rate bounds, modes, references)
// included, and the model is made for the opposite side: model.side = opposite(their side), and
// model.provenance.mirrored_from = their side. Throws as calibrate does.
Result calibrate_mirrored(const std::vector<Trial>& other_pair, const MethodParams& params);

// The source (lab, data set) of each trial, as the unlike-walker guard's source folds group them: the first
// folder of its name below the folder all the names share ("data/bandai-namco-2/x.bvh" and
// "data/btkdata-pig/y.c3d" -> "bandai-namco-2", "btkdata-pig"; a file directly in the shared folder is its
// own source ""). The folder, not the importer format: one lab's data can come in two formats (the
// biomechzoo children are CSV exports beside two raw C3D files) and two labs in one.
std::vector<std::string> source_keys(const std::vector<Trial>& trials);

// The documented rule for the reference clusters: among clusters with at least min_cluster_size members,
// the `count`-subset whose reference matrix [ybar_1 ... ybar_count] has the smallest 2-norm condition
// number (ties: more members). Returns cluster indices in ascending order; *condition gets its condition.
// Throws InputError when fewer than `count` clusters exist or every subset is singular.
std::vector<int> select_representatives(const Eigen::MatrixXd& cluster_leg_means,
                                        const std::vector<int>& sizes, const ReferenceParams& params,
                                        double* condition);

}  // namespace rehab::calibration
