#include "rehab/components/yaml_fields.hpp"

#include <cstdlib>

#include "rehab/core/error.hpp"

namespace rehab::components {

std::string yaml_scalar(const YAML::Node& n, const std::string& where) {
  if (!n.IsDefined()) throw InputError(where + ": missing (a single value is needed)");
  if (n.IsNull()) throw InputError(where + ": empty (a single value is needed)");
  if (!n.IsScalar()) throw InputError(where + ": must be a single value");
  return n.as<std::string>();
}

int yaml_integer(const YAML::Node& n, const std::string& where, long min, long max) {
  const std::string text = yaml_scalar(n, where);
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v < min || v > max)
    throw InputError(where + ": '" + text + "' is not a whole number " + std::to_string(min) + "-" +
                     std::to_string(max));
  return static_cast<int>(v);
}

void check_fields(const YAML::Node& map, const std::set<std::string>& known, const std::string& where) {
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  for (const auto& kv : map) {
    const std::string key = yaml_scalar(kv.first, where + ": a field name");
    if (!known.count(key)) throw InputError(where + ": unknown field '" + key + "' (known: " + list + ")");
  }
}

void flatten_parameters(const YAML::Node& n, const std::string& prefix, const std::string& where,
                        std::vector<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = yaml_scalar(kv.first, where);
      flatten_parameters(kv.second, prefix.empty() ? key : prefix + "." + key, where + "." + key, out);
    }
    return;
  }
  if (!n.IsScalar()) throw InputError(where + ": a parameter value must be a single value");
  out.push_back(prefix + "=" + n.as<std::string>());
}

}  // namespace rehab::components
