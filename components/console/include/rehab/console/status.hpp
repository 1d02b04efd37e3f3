// What the console knows of the rig, and its `status` frame (docs/CONSOLE.md "Status fields"): pure, no DDS.
// rehab-console fills a RigStatus from rt/diagnostics, rt/rehab/actuator/safety and
// rt/rehab/calibration/model and renders it with status_json for the page's status frame and GET
// /status.json.
//
//   RigStatus s;
//   s.take_diagnostics({"rehab/mapper", 0, "active", "host", {{"state", "active"}}}, now_s);
//   std::string json = status_json(s, now_s, /*clients=*/2);
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rehab::console {

struct NodeReport {
  std::string name;  // as on rt/diagnostics ("rehab/mapper")
  std::uint8_t level = 0;
  std::string message;
  std::string host;  // hardware_id
  std::vector<std::pair<std::string, std::string>> values;
};

// The latest rt/rehab/actuator/safety, the fields the page shows (angles are not among them).
struct ActuatorReport {
  std::string state, cause, detail;
  bool estop_latched = false;
  std::uint64_t stops = 0;
  std::uint64_t estop_commands = 0, rearm_commands = 0;
  bool last_rearm_accepted = false;
  std::string last_rearm_reason;
  std::vector<int> limited;
  bool operator==(const ActuatorReport& o) const;
};

struct Table1Row {
  std::string name;  // "y1 hip trough"
  double mean_deg = 0.0, std_deg = 0.0;
};
struct ModelReport {
  std::string sha256, created_utc;
  std::vector<Table1Row> table1;  // the model's linear-map residuals (the paper's Table I)
};

class RigStatus final {
 public:
  // Each returns true when what the page shows changed (a status frame is then due at once): a node's
  // lifecycle state or level, the actuator's state, cause, latch, stops or re-arm outcome, a new model.
  bool take_diagnostics(const NodeReport& report, double now_s);
  bool take_actuator(const ActuatorReport& report);
  bool take_model(const ModelReport& model);

  const std::map<std::string, std::pair<NodeReport, double>>& nodes() const { return nodes_; }
  const std::optional<ActuatorReport>& actuator() const { return actuator_; }
  const std::optional<ModelReport>& model() const { return model_; }

 private:
  std::map<std::string, std::pair<NodeReport, double>> nodes_;  // by short name, with the time it came
  std::optional<ActuatorReport> actuator_;
  std::optional<ModelReport> model_;
};

// The value of `key` in a node's report, or nullopt.
std::optional<std::string> value_of(const NodeReport& r, const std::string& key);

// {"op":"status","nodes":[...],"mapper":{..}|null,"actuator":{..}|null,"calibration":{..}|null,"clients":n}
std::string status_json(const RigStatus& s, double now_s, std::size_t clients);

}  // namespace rehab::console
