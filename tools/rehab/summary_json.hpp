// Evaluation results as JSON (docs/METRICS.md describes every field).
#pragma once

#include <map>
#include <nlohmann/json.hpp>

#include "rehab/core/evaluation.hpp"

namespace rehab::cli {

nlohmann::json to_json(const Summary& summary, bool with_cycles);
// The selected mode's figures at top level, every mode's under "modes".
nlohmann::json evaluation_json(const std::map<MapperMode, Summary>& by_mode, MapperMode primary);
void write_json(const nlohmann::json& j, const std::string& path);

}  // namespace rehab::cli
