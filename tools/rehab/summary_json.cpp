#include "summary_json.hpp"

#include <cmath>
#include <fstream>

#include "cli_common.hpp"
#include "rehab/core/error.hpp"

namespace rehab::cli {

namespace {

// JSON has no NaN: a figure that could not be computed is null.
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json stat_s(const Stat& s) {
  return {{"mean_s", number(s.mean)}, {"std_s", number(s.std)}, {"count", s.count}};
}
nlohmann::json stat_plain(const Stat& s) {
  return {
      {"mean", number(s.mean)}, {"std", number(s.std)}, {"mean_abs", number(s.mean_abs)}, {"count", s.count}};
}
nlohmann::json joint(const JointError& j) {
  return {{"mean_deg", number(j.mean_deg)},
          {"std_deg", number(j.std_deg)},
          {"rmse_deg", number(j.rmse_deg)},
          {"samples", j.samples}};
}

}  // namespace

nlohmann::json to_json(const Summary& s, bool with_cycles) {
  nlohmann::json rejected = nlohmann::json::object();
  for (std::size_t r = 1; r < kCycleRejectCount; ++r)
    rejected[std::string(to_string(static_cast<CycleReject>(r)))] = s.rejected[r];
  nlohmann::json j;
  j["cycles"] = {
      {"used", s.cycles_used}, {"rejected", rejected}, {"out_of_calibration", s.out_of_calibration}};
  j["table1"] = {
      {"mean_deg",
       {number(s.table1_mean[0]), number(s.table1_mean[1]), number(s.table1_mean[2]),
        number(s.table1_mean[3])}},
      {"std_deg",
       {number(s.table1_std[0]), number(s.table1_std[1]), number(s.table1_std[2]), number(s.table1_std[3])}}};
  j["table2"] = {{"phase_error_s", stat_plain(s.phase_error_s)},
                 {"phase_error_pct", stat_plain(s.phase_error_pct)},
                 {"hip", joint(s.hip)},
                 {"knee", joint(s.knee)}};
  j["table3"] = {{"original", stat_s(s.table3_original)}, {"output", stat_s(s.table3_output)}};
  j["concurrent"] = {{"hip", joint(s.hip_concurrent)},
                     {"knee", joint(s.knee_concurrent)},
                     {"phase_error_pct", stat_plain(s.phase_concurrent_pct)},
                     {"knee_peak_error_deg", stat_plain(s.knee_peak_concurrent_deg)}};
  j["cycle_duration"] = {{"original", stat_s(s.cycle_original_s)}, {"output", stat_s(s.cycle_output_s)}};
  j["setpoint_step"] = {{"max_hip_deg", number(s.max_step_hip_deg)},
                        {"max_knee_deg", number(s.max_step_knee_deg)}};
  if (with_cycles) {
    nlohmann::json cycles = nlohmann::json::array();
    for (const CycleScore& c : s.cycles) {
      cycles.push_back({{"trial", c.trial},
                        {"cycle", c.cycle},
                        {"t_begin_s", number(c.t_begin_s)},
                        {"duration_s", number(c.duration_s)},
                        {"hip_rmse_deg", number(c.hip_rmse_deg)},
                        {"knee_rmse_deg", number(c.knee_rmse_deg)},
                        {"phase_error_s", number(c.phase_error_s)},
                        {"phase_error_pct", number(c.phase_error_pct)},
                        {"arm_leg_original_s", number(c.arm_leg_original_s)},
                        {"arm_leg_output_s", number(c.arm_leg_output_s)},
                        {"samples", c.samples},
                        {"out_of_calibration", c.out_of_calibration}});
    }
    j["per_cycle"] = cycles;
  }
  return j;
}

nlohmann::json evaluation_json(const std::map<MapperMode, Summary>& by_mode, MapperMode primary) {
  const Summary& p = by_mode.at(primary);
  nlohmann::json j = to_json(p, /*with_cycles=*/true);
  j["mode"] = std::string(to_string(primary));
  // The figure of merit: the leading mode's played (concurrent) error, beside the baseline's.
  nlohmann::json played = {{"hip_rmse_deg", number(p.hip_concurrent.rmse_deg)},
                           {"knee_rmse_deg", number(p.knee_concurrent.rmse_deg)},
                           {"knee_peak_time_pct_mean_abs", number(p.phase_concurrent_pct.mean_abs)},
                           {"knee_peak_value_deg_mean_abs", number(p.knee_peak_concurrent_deg.mean_abs)}};
  const auto base = by_mode.find(MapperMode::kBaseline);
  if (base != by_mode.end()) {
    const Summary& b = base->second;
    played["baseline_hip_rmse_deg"] = number(b.hip_concurrent.rmse_deg);
    played["baseline_knee_rmse_deg"] = number(b.knee_concurrent.rmse_deg);
    played["hip_vs_baseline_pct"] =
        number(100.0 * (p.hip_concurrent.rmse_deg / b.hip_concurrent.rmse_deg - 1.0));
    played["knee_vs_baseline_pct"] =
        number(100.0 * (p.knee_concurrent.rmse_deg / b.knee_concurrent.rmse_deg - 1.0));
  }
  j["played"] = played;
  nlohmann::json modes = nlohmann::json::object();
  for (const auto& [mode, s] : by_mode) modes[std::string(to_string(mode))] = to_json(s, false);
  j["modes"] = modes;
  return j;
}

void write_json(const nlohmann::json& j, const std::string& path) {
  ensure_parent_dir(path);
  std::ofstream out(path);
  require(static_cast<bool>(out), path + ": cannot open for writing");
  out << j.dump(2) << "\n";
  out.flush();
  require(static_cast<bool>(out), path + ": write failed");
}

}  // namespace rehab::cli
