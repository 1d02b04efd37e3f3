// The report's figures, one function per kind, each built from plot.hpp pieces (docs/REPORT.md shows
// what each one says). They only read the Session; render() and write_png() turn them into files.
#pragma once

#include "rehab/report/plot.hpp"
#include "rehab/report/session.hpp"

namespace rehab::report {

// 1 (paper Fig. 3): each joint's rate of change over one trial, the band-pass bounds, rejected samples.
Figure rate_filter_figure(const SessionTrial& trial);

// 2 (paper Fig. 4): the calibration feature vectors in four 2-D views, coloured by k-means cluster, the
// representative clusters' centres marked.
Figure feature_figure(const Model& model);

// 3: the reference curve of each representative cluster, hip and knee: the cluster's mean time-normalised
// curve (when `members` holds the calibration cycles) and its Fourier fit; the baseline's mean curve.
Figure reference_curves_figure(const Model& model, const CalibrationCurves& members);

// 3s: a self (mirrored) model's curves, the patient's healthy leg mirrored onto the driven side: its
// calibration cycles (when `members` holds them), reference curves and mean curve, beside `population`'s
// reference and mean curves (when given) and, for a blend, the mix of the two mean curves at its weight.
// Throws InputError when `self` is not mirrored or `population` is for another side.
Figure self_reference_figure(const Model& self, const Model* population, const CalibrationCurves& members);

// 4 (paper Figs. 5-6): the real leg, the leading mode's and the baseline's output translated back one cycle,
// hip and knee.
Figure restoration_figure(const SessionTrial& trial, MapperMode primary);
// 4b: every other mode as a small multiple (hip row, knee row, shared y axes), over the real leg.
Figure restoration_modes_figure(const SessionTrial& trial, MapperMode primary);

// 5 (paper Fig. 7): the arm and the leg the rig plays at the same time (no shift), with the shoulder and
// played hip peaks of each cycle marked (Table III).
Figure arm_leg_figure(const SessionTrial& trial, MapperMode primary);

// C: several models' setpoints played over one trial (no shift: what the rig plays at t), hip and knee, over
// the measured leg; `labels` names each run, in the same order.
Figure played_models_figure(const Trial& trial, const std::string& trial_path,
                            const std::vector<std::string>& labels, const std::vector<const TrialRun*>& runs);

// 6a: per-cycle played hip and knee RMSE and Table II phase error, trial by trial with boundaries, the worst
// trials named, every mode.
Figure cycle_error_figure(const Session& session);

// 6b: histograms of the Table I residuals y' - y per component, beside the paper's normal law.
Figure residual_figure(const std::vector<Eigen::Vector4d>& residuals);

// P: the sessions of one patient in order: played hip and knee RMSE (with the baseline's), cycles, protective
// stops and clamped periods per session.
Figure progress_figure(const std::vector<SessionProgress>& sessions, MapperMode primary);

}  // namespace rehab::report
