#include "rehab/core/params.hpp"

#include <cmath>
#include <string>
#include <type_traits>

#include "rehab/core/error.hpp"

namespace rehab {

std::string_view to_string(MapperMode mode) {
  switch (mode) {
    case MapperMode::kPaper:
      return "paper";
    case MapperMode::kBaseline:
      return "baseline";
    case MapperMode::kPaperTimed:
      return "paper-timed";
    case MapperMode::kWholeCycle:
      return "whole-cycle";
    case MapperMode::kShape:
      return "shape";
    case MapperMode::kWholeCyclePhase:
      return "whole-cycle-phase";
  }
  return "unknown";
}

const std::vector<MapperMode>& all_mapper_modes() {
  static const std::vector<MapperMode> modes = {MapperMode::kPaper,      MapperMode::kBaseline,
                                                MapperMode::kPaperTimed, MapperMode::kShape,
                                                MapperMode::kWholeCycle, MapperMode::kWholeCyclePhase};
  return modes;
}

std::string mapper_mode_names() {
  std::string names;
  for (MapperMode m : all_mapper_modes()) names += (names.empty() ? "" : ", ") + std::string(to_string(m));
  return names;
}

std::optional<MapperMode> parse_mapper_mode(std::string_view text) {
  for (MapperMode m : all_mapper_modes())
    if (text == to_string(m)) return m;
  return std::nullopt;
}

namespace {

void require_range(double value, double lo, double hi, const char* name) {
  require(std::isfinite(value) && value >= lo && value <= hi,
          std::string("parameter ") + name + " = " + std::to_string(value) + " is outside [" +
              std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

}  // namespace

void validate(const MethodParams& p) {
  require_range(p.rate_filter.lower_percentile, 0.0, 50.0, "rate_filter.lower_percentile");
  require_range(p.rate_filter.upper_percentile, 50.0, 100.0, "rate_filter.upper_percentile");
  require_range(p.rate_filter.margin_fraction, 0.0, 10.0, "rate_filter.margin_fraction");
  require_range(p.rate_filter.max_hold_s, 0.0, 5.0, "rate_filter.max_hold_s");
  require_range(p.rate_filter.min_half_width_deg_s, 0.0, 1e5, "rate_filter.min_half_width_deg_s");
  require_range(p.segmentation.window_s, 0.2, 30.0, "segmentation.window_s");
  require_range(p.segmentation.hysteresis_fraction, 0.0, 0.49, "segmentation.hysteresis_fraction");
  require_range(p.segmentation.min_amplitude_deg, 0.0, 180.0, "segmentation.min_amplitude_deg");
  require_range(p.segmentation.warmup_s, 0.0, 30.0, "segmentation.warmup_s");
  require_range(p.segmentation.min_cycle_s, 0.05, 10.0, "segmentation.min_cycle_s");
  require_range(p.segmentation.max_cycle_s, p.segmentation.min_cycle_s, 30.0, "segmentation.max_cycle_s");
  require_range(p.segmentation.max_disturbed_fraction, 0.0, 1.0, "segmentation.max_disturbed_fraction");
  require(p.features.smoothing_samples >= 1 && p.features.smoothing_samples % 2 == 1 &&
              p.features.smoothing_samples <= 101,
          "parameter features.smoothing_samples must be odd and in [1, 101], got " +
              std::to_string(p.features.smoothing_samples));
  require(p.kmeans.clusters >= 1 && p.kmeans.clusters <= 100,
          "parameter kmeans.clusters must be in [1, 100]");
  require(p.kmeans.restarts >= 1 && p.kmeans.restarts <= 1000,
          "parameter kmeans.restarts must be in [1, 1000]");
  require(p.kmeans.max_iterations >= 1, "parameter kmeans.max_iterations must be >= 1");
  require(p.reference.count == 4,
          "parameter reference.count must be 4: y' = sum a_k ybar_k is a square 4x4 system");
  require(p.reference.min_cluster_size >= 1, "parameter reference.min_cluster_size must be >= 1");
  require(p.reference.fourier_order >= 0 && p.reference.fourier_order <= 20,
          "parameter reference.fourier_order must be in [0, 20]");
  require(p.reference.curve_samples >= 2 * p.reference.fourier_order + 1 && p.reference.curve_samples <= 1000,
          "parameter reference.curve_samples must be in [2 fourier_order + 1, 1000]");
  require(p.whole_cycle.arm_fourier_order >= 0 && p.whole_cycle.arm_fourier_order <= 10,
          "parameter whole_cycle.arm_fourier_order must be in [0, 10]");
  require(p.whole_cycle.cv_folds >= 2 && p.whole_cycle.cv_folds <= 50,
          "parameter whole_cycle.cv_folds must be in [2, 50]");
  require(p.whole_cycle.max_neighbours >= 0 && p.whole_cycle.max_neighbours <= 32,
          "parameter whole_cycle.max_neighbours must be in [0, 32]");
  require(p.whole_cycle.neighbour_fallback == 0 || p.whole_cycle.neighbour_fallback == 1,
          "parameter whole_cycle.neighbour_fallback must be 0 or 1");
  require(p.whole_cycle.baseline_guard == 0 || p.whole_cycle.baseline_guard == 1,
          "parameter whole_cycle.baseline_guard must be 0 or 1");
  require_range(p.phase.rate_time_constant_s, 0.0, 1.0, "phase.rate_time_constant_s");
  require_range(p.phase.max_speed, 1.0, 10.0, "phase.max_speed");
  require_range(p.phase.follow_s, 0.0, 1.0, "phase.follow_s");
  require(p.phase.choose_play == 0 || p.phase.choose_play == 1, "parameter phase.choose_play must be 0 or 1");
  require(p.amplitude.adapt_cycles >= 0 && p.amplitude.adapt_cycles <= 100,
          "parameter amplitude.adapt_cycles must be in [0, 100] (0 = off)");
  require_range(p.amplitude.max_scale, 1.0, 10.0, "amplitude.max_scale");
  require(p.amplitude.adapt_offset == 0 || p.amplitude.adapt_offset == 1,
          "parameter amplitude.adapt_offset must be 0 or 1");
  require_range(p.blend.hand_over_s, 0.0, p.segmentation.min_cycle_s, "blend.hand_over_s");
  require(p.calibration.min_cycles >= 6,
          "parameter calibration.min_cycles must be >= 6 (5 unknowns per row)");
}

namespace {

template <typename T>
T parse_number(const std::string& name, const std::string& text) {
  std::size_t used = 0;
  T value{};
  bool ok = true;
  try {
    if constexpr (std::is_same_v<T, double>) {
      value = std::stod(text, &used);
      ok = std::isfinite(value);
    } else if constexpr (std::is_same_v<T, int>) {
      value = std::stoi(text, &used);
    } else {
      ok = !text.empty() && text[0] != '-';
      value = std::stoull(text, &used);
    }
  } catch (const std::exception&) {
    ok = false;
  }
  require(ok && used == text.size() && !text.empty(),
          "parameter " + name + ": '" + text + "' is not a valid " +
              (std::is_same_v<T, double> ? "number" : "whole number"));
  return value;
}

}  // namespace

void set_param(MethodParams& params, const std::string& name, const std::string& value) {
  if (name == "mode") {
    const auto mode = parse_mapper_mode(value);
    require(mode.has_value(), "parameter mode: '" + value + "' is not one of " + mapper_mode_names());
    params.mode = *mode;
    return;
  }
  bool found = false;
  visit_params(params, [&](const char* field, auto& slot) {
    if (name != field) return;
    found = true;
    slot = parse_number<std::decay_t<decltype(slot)>>(name, value);
  });
  if (!found) {
    std::string known = "mode";
    visit_params(params, [&](const char* field, auto&) { known += std::string(", ") + field; });
    throw InputError("unknown parameter '" + name + "'; known: " + known);
  }
}

}  // namespace rehab
