// The model file: versioned, human-readable YAML (docs/FORMATS.md) that round-trips exactly.
//
//   rehab::io::save_model(model, "out/model.yaml");
//   rehab::Model m = rehab::io::load_model("out/model.yaml");   // bit-identical numbers
//
// Numbers are written in the shortest form that reads back to the same double. A malformed, truncated
// or wrong-version file is an InputError naming the file and the field.
#pragma once

#include <string>

#include "rehab/core/model.hpp"

namespace rehab::io {

std::string model_to_yaml(const Model& model);
Model model_from_yaml(const std::string& text, const std::string& source_name);

void save_model(const Model& model, const std::string& path);
Model load_model(const std::string& path);

// The current UTC time as ISO 8601 ("2026-12-14T21:00:00Z"): the date in a model's provenance.
std::string utc_now_iso8601();

}  // namespace rehab::io
