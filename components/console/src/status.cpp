#include "rehab/console/status.hpp"

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace rehab::console {

using nlohmann::json;

bool ActuatorReport::operator==(const ActuatorReport& o) const {
  return state == o.state && cause == o.cause && detail == o.detail && estop_latched == o.estop_latched &&
         stops == o.stops && estop_commands == o.estop_commands && rearm_commands == o.rearm_commands &&
         last_rearm_accepted == o.last_rearm_accepted && last_rearm_reason == o.last_rearm_reason &&
         limited == o.limited;
}

std::optional<std::string> value_of(const NodeReport& r, const std::string& key) {
  for (const auto& [k, v] : r.values)
    if (k == key) return v;
  return std::nullopt;
}

namespace {

std::string short_name(const std::string& name) {
  const std::string prefix = "rehab/";
  return name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
}

// A counter the node reports as text, as a JSON number; null when absent or not a whole number.
json count_of(const NodeReport& r, const std::string& key) {
  const auto v = value_of(r, key);
  if (!v || v->empty()) return nullptr;
  char* end = nullptr;
  const unsigned long long n = std::strtoull(v->c_str(), &end, 10);
  if (*end != '\0' || (*v)[0] == '-') return nullptr;
  return n;
}

json text_of(const NodeReport& r, const std::string& key) {
  const auto v = value_of(r, key);
  return v ? json(*v) : json(nullptr);
}

const NodeReport* node(const RigStatus& s, const std::string& name) {
  const auto it = s.nodes().find(name);
  return it == s.nodes().end() ? nullptr : &it->second.first;
}

json mapper_json(const RigStatus& s) {
  const NodeReport* m = node(s, "mapper");
  if (!m) return nullptr;
  return {{"mode", text_of(*m, "mode")},
          {"cycles_accepted", count_of(*m, "cycles_accepted")},
          {"cycles_rejected", count_of(*m, "cycles_rejected")},
          {"out_of_calibration", count_of(*m, "out_of_calibration")}};
}

json actuator_json(const RigStatus& s) {
  if (!s.actuator()) return nullptr;
  const ActuatorReport& a = *s.actuator();
  return {{"state", a.state},
          {"cause", a.cause},
          {"detail", a.detail},
          {"estop_latched", a.estop_latched},
          {"stops", a.stops},
          {"last_rearm_accepted", a.last_rearm_accepted},
          {"last_rearm_reason", a.last_rearm_reason},
          {"limited", a.limited}};
}

json calibration_json(const RigStatus& s) {
  const NodeReport* c = node(s, "calibration");
  if (!c && !s.model()) return nullptr;
  json model = nullptr;
  if (s.model()) {
    json rows = json::array();
    for (const Table1Row& r : s.model()->table1)
      rows.push_back({{"name", r.name},
                      {"value", std::isfinite(r.mean_deg) ? json(r.mean_deg) : json(nullptr)},
                      {"std", std::isfinite(r.std_deg) ? json(r.std_deg) : json(nullptr)}});
    model = {{"sha256", s.model()->sha256}, {"created_utc", s.model()->created_utc}, {"table1", rows}};
  }
  if (!c)
    return {{"state", nullptr},  {"session", nullptr}, {"trials", nullptr},
            {"cycles", nullptr}, {"samples", nullptr}, {"model", model}};
  // rehab-calibration says "collecting" while a session runs and fits within the stop command itself. While
  // it collects, the trials are those seen so far and the cycles are not known before the fit; after it,
  // both are the fit's.
  json session = text_of(*c, "session");
  const bool collecting = session == "collecting";
  if (collecting) session = "running";
  return {{"state", text_of(*c, "state")},
          {"session", session},
          {"trials", count_of(*c, collecting ? "session_trials" : "fit_trials")},
          {"cycles", collecting ? json(nullptr) : count_of(*c, "fit_cycles_used")},
          {"samples", count_of(*c, collecting ? "arm_samples" : "fit_samples")},
          {"model", model}};
}

}  // namespace

bool RigStatus::take_diagnostics(const NodeReport& report, double now_s) {
  const std::string name = short_name(report.name);
  const auto it = nodes_.find(name);
  const bool changed = it == nodes_.end() || it->second.first.level != report.level ||
                       value_of(it->second.first, "state") != value_of(report, "state");
  nodes_[name] = {report, now_s};
  return changed;
}

bool RigStatus::take_actuator(const ActuatorReport& report) {
  const bool changed = !actuator_ || !(*actuator_ == report);
  actuator_ = report;
  return changed;
}

bool RigStatus::take_model(const ModelReport& model) {
  const bool changed = !model_ || model_->sha256 != model.sha256;
  model_ = model;
  return changed;
}

std::string status_json(const RigStatus& s, double now_s, std::size_t clients) {
  json nodes = json::array();
  for (const auto& [name, entry] : s.nodes()) {
    const NodeReport& r = entry.first;
    json values = json::object();
    for (const auto& [k, v] : r.values) values[k] = v;
    nodes.push_back({{"name", name},
                     {"state", text_of(r, "state")},
                     {"level", r.level == 0   ? "OK"
                               : r.level == 1 ? "WARN"
                               : r.level == 2 ? "ERROR"
                                              : "STALE"},
                     {"message", r.message},
                     {"host", r.host},
                     {"age_s", std::max(0.0, now_s - entry.second)},
                     {"values", values}});
  }
  return json{{"op", "status"},
              {"nodes", nodes},
              {"mapper", mapper_json(s)},
              {"actuator", actuator_json(s)},
              {"calibration", calibration_json(s)},
              {"clients", clients}}
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace rehab::console
