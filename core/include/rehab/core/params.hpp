// Parameters of the method, grouped by step. Defaults are the documented choices (docs/METHOD.md);
// every value is saved in the model file, so a model always knows how it was made.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rehab {

// How the restored leg cycle is produced (issue: `paper` is the reference, `baseline` the honest floor).
enum class MapperMode {
  kPaper,       // y' = T x + b, weights of 4 reference vectors, weighted reference curves, fixed period
  kBaseline,    // mean calibration leg curve, time-scaled to the last arm cycle; ignores arm amplitude
  kPaperTimed,  // the paper's curve, but its duration follows the arm (isolates the timing change)
  kWholeCycle,  // ridge regression from the whole arm cycle (Fourier coefficients + duration) to the
                // leg's Fourier coefficients, duration following the arm
  kShape,       // the mean calibration curve scaled through the predicted extremes y' = T x + b (clamped
                // to the calibration range): well conditioned, no reference weights; duration follows the arm
  kWholeCyclePhase,  // the whole-cycle curve, played at a continuous estimate of the arm's phase (a phase
                     // portrait of the shoulder) instead of elapsed time / last cycle's duration
};
std::string_view to_string(MapperMode mode);
std::optional<MapperMode> parse_mapper_mode(std::string_view text);
// Every mode, in a fixed order: evaluations and reports list them all.
const std::vector<MapperMode>& all_mapper_modes();
std::string mapper_mode_names();  // "paper, baseline, ...": for messages

struct RateFilterParams {
  // Bounds per channel on the backward-difference rate (deg/s): [P_lo - m*R, P_hi + m*R] over all
  // calibration samples, with R = P_hi - P_lo. Percentiles, not mean +- k sd: rates of a swinging limb
  // are far from normal, and a handful of spikes must not widen the band.
  double lower_percentile = 0.5;
  double upper_percentile = 99.5;
  double margin_fraction = 0.25;
  // A run of rejected samples longer than this is a real step, not a spike: the filter re-anchors.
  double max_hold_s = 0.10;
  // The band is never narrower than +-this: rates learned on one pace must not reject a patient's faster
  // (genuine) walking. Arm and leg swing stay below ~500 deg/s; a marker swap is thousands of deg/s.
  double min_half_width_deg_s = 500.0;
};

struct SegmentationParams {
  // A cycle starts when the driving shoulder's flexion rises through centre + h after having been below
  // centre - h; centre and amplitude come from the min/max of the last `window_s` of valid samples and
  // h = hysteresis_fraction * amplitude.
  double window_s = 2.0;
  double hysteresis_fraction = 0.15;
  double min_amplitude_deg = 3.0;       // below this the arm is treated as held still: no cycles
  double warmup_s = 0.6;                // history needed before the first boundary
  double min_cycle_s = 0.5;             // a crossing sooner than this after a boundary is a wiggle
  double max_cycle_s = 2.5;             // a longer cycle is rejected (pause, stop, lost tracking)
  double max_disturbed_fraction = 0.2;  // a cycle with more rate-rejected samples is rejected
};

struct FeatureParams {
  int smoothing_samples = 5;  // centred moving average before taking troughs and peaks (odd)
};

struct KMeansParams {
  int clusters = 9;
  int restarts = 10;
  int max_iterations = 300;
  std::uint64_t seed = 20190701;
};

struct ReferenceParams {
  int count = 4;             // reference vectors / curves (the paper: 4)
  int min_cluster_size = 2;  // smaller clusters are never representatives
  int fourier_order = 6;     // harmonics in each reference curve
  int curve_samples = 100;   // points of a time-normalised cycle
};

struct CalibrationParams {
  int min_cycles = 10;  // least squares with 5 unknowns per row needs clearly more rows than that
};

struct WholeCycleParams {
  int arm_fourier_order = 4;  // harmonics of each time-normalised arm curve used as inputs
  int cv_folds = 5;           // ridge strength chosen by k-fold cross-validation over calibration trials
  // Largest k tried for blending the ridge with the k nearest calibration cycles (k and the blend weight are
  // chosen by the same cross-validation; 0 = ridge alone).
  int max_neighbours = 16;
  // 1: an out-of-calibration cycle plays the k nearest calibration cycles' curve instead of the mean curve.
  int neighbour_fallback = 1;
  // 1: calibration chooses the unlike-walker guard (baseline_guard.hpp) by cross-validation; 0: none.
  int baseline_guard = 1;
};

struct PhaseParams {
  // Low-pass time constant of the shoulder rate on the phase portrait's velocity axis: smooths sample noise,
  // short against a ~1 s arm cycle.
  double rate_time_constant_s = 0.02;
  // The played phase never advances faster than this x the last cycle's mean rate (1 / duration): a noisy
  // portrait cannot make the leg jump.
  double max_speed = 2.0;
  // The played phase's rate follows the estimate with this time constant and changes by at most one mean
  // rate per follow_s seconds, so a hold ends, and a catch-up starts, without a step (docs/METHOD.md §10).
  // 0 = the former play: the phase goes straight to the estimate within the max_speed bound.
  double follow_s = 0.1;
  // 1: calibration chooses whether the whole-cycle mode plays its curve by the clock (elapsed / the last
  // cycle's duration) or by the arm's estimated phase, by the trial-grouped cross-validation of the played
  // error (Model::whole_cycle_play), and max_speed and follow_s on a fixed grid by the same folds (written
  // to the model's params); 0: by the clock, with the values given.
  int choose_play = 0;
};

struct AmplitudeParams {
  // 0 = off. Otherwise the shoulder and elbow curves are scaled about their cycle mean toward the calibration
  // mean amplitude, with a per-channel factor learned from the session's first adapt_cycles accepted cycles
  // and bounded to [1 / max_scale, max_scale].
  int adapt_cycles = 0;
  double max_scale = 2.0;
  // 1: from the same first adapt_cycles cycles, also shift each arm channel so that the session's mean
  // mid-range ((peak + trough) / 2) lands on the calibration's: the patient's own arm offset (a cuff or
  // sensor mounted differently, a lab's angle zero) removed before mapping. 0 = scale only.
  int adapt_offset = 0;
};

struct BlendParams {
  // Where the played leg curve hands over to the next one (a new restored cycle, the resume after a hold, a
  // model swap) the output blends from the previous curve continued into the new one over this many seconds,
  // so its value and slope stay continuous (docs/METHOD.md §10). 0 = off: the output may step.
  double hand_over_s = 0.3;
};

struct MethodParams {
  RateFilterParams rate_filter;
  SegmentationParams segmentation;
  FeatureParams features;
  KMeansParams kmeans;
  ReferenceParams reference;
  CalibrationParams calibration;
  WholeCycleParams whole_cycle;
  PhaseParams phase;
  AmplitudeParams amplitude;
  BlendParams blend;
  MapperMode mode = MapperMode::kWholeCycle;  // the best measured mode (docs/ACCURACY.md)
};

// Throws InputError naming the first parameter out of range.
void validate(const MethodParams& params);

// The one list of numeric parameters by dotted name ("kmeans.clusters"), for the model file, --set and
// params files. `visit(name, field)` is called with double&, int& or std::uint64_t& fields, in file order.
template <typename Params, typename Visitor>
void visit_params(Params& p, Visitor&& visit) {
  visit("rate_filter.lower_percentile", p.rate_filter.lower_percentile);
  visit("rate_filter.upper_percentile", p.rate_filter.upper_percentile);
  visit("rate_filter.margin_fraction", p.rate_filter.margin_fraction);
  visit("rate_filter.max_hold_s", p.rate_filter.max_hold_s);
  visit("rate_filter.min_half_width_deg_s", p.rate_filter.min_half_width_deg_s);
  visit("segmentation.window_s", p.segmentation.window_s);
  visit("segmentation.hysteresis_fraction", p.segmentation.hysteresis_fraction);
  visit("segmentation.min_amplitude_deg", p.segmentation.min_amplitude_deg);
  visit("segmentation.warmup_s", p.segmentation.warmup_s);
  visit("segmentation.min_cycle_s", p.segmentation.min_cycle_s);
  visit("segmentation.max_cycle_s", p.segmentation.max_cycle_s);
  visit("segmentation.max_disturbed_fraction", p.segmentation.max_disturbed_fraction);
  visit("features.smoothing_samples", p.features.smoothing_samples);
  visit("kmeans.clusters", p.kmeans.clusters);
  visit("kmeans.restarts", p.kmeans.restarts);
  visit("kmeans.max_iterations", p.kmeans.max_iterations);
  visit("kmeans.seed", p.kmeans.seed);
  visit("reference.count", p.reference.count);
  visit("reference.min_cluster_size", p.reference.min_cluster_size);
  visit("reference.fourier_order", p.reference.fourier_order);
  visit("reference.curve_samples", p.reference.curve_samples);
  visit("calibration.min_cycles", p.calibration.min_cycles);
  visit("whole_cycle.arm_fourier_order", p.whole_cycle.arm_fourier_order);
  visit("whole_cycle.cv_folds", p.whole_cycle.cv_folds);
  visit("whole_cycle.max_neighbours", p.whole_cycle.max_neighbours);
  visit("whole_cycle.neighbour_fallback", p.whole_cycle.neighbour_fallback);
  visit("whole_cycle.baseline_guard", p.whole_cycle.baseline_guard);
  visit("phase.rate_time_constant_s", p.phase.rate_time_constant_s);
  visit("phase.max_speed", p.phase.max_speed);
  visit("phase.follow_s", p.phase.follow_s);
  visit("phase.choose_play", p.phase.choose_play);
  visit("amplitude.adapt_cycles", p.amplitude.adapt_cycles);
  visit("amplitude.max_scale", p.amplitude.max_scale);
  visit("amplitude.adapt_offset", p.amplitude.adapt_offset);
  visit("blend.hand_over_s", p.blend.hand_over_s);
}

// Sets one parameter from text ("kmeans.clusters", "5"); "mode" takes a MapperMode name.
// Throws InputError for an unknown name or a value that does not parse as the field's type.
void set_param(MethodParams& params, const std::string& name, const std::string& value);

}  // namespace rehab
