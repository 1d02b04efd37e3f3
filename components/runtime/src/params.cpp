#include "rehab/components/params.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

void flatten(const YAML::Node& node, const std::string& prefix, const std::string& source, Params& out) {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      require(kv.first.IsScalar(), source + ": parameter '" + prefix + "': a name is not a single value");
      const std::string key = kv.first.as<std::string>();
      flatten(kv.second, prefix.empty() ? key : prefix + "." + key, source, out);
    }
    return;
  }
  require(!node.IsSequence(), source + ": parameter '" + prefix + "': lists are not supported");
  require(!prefix.empty(), source + ": ros__parameters must be a map of names to values");
  out.set(prefix, node.IsNull() ? std::string() : node.as<std::string>(), source);
}

std::string where(const std::string& name, const std::string& source) {
  return "parameter '" + name + "' (from " + source + ")";
}

}  // namespace

Params Params::from_yaml_file(const std::string& path, const std::string& node) {
  std::ifstream in(path, std::ios::binary);
  require(static_cast<bool>(in), path + ": cannot open the params file");
  std::ostringstream text;
  text << in.rdbuf();
  return from_yaml_text(text.str(), path, node);
}

Params Params::from_yaml_text(const std::string& text, const std::string& source, const std::string& node) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ": not valid YAML: " + e.what());
  }
  require(root.IsMap(), source + ": expected a map of node names to 'ros__parameters'");
  Params p;
  bool found = false;
  // "/**" first so that the node's own entry overrides it.
  for (const std::string& key : {std::string("/**"), node, "/" + node}) {
    const YAML::Node entry = root[key];
    if (!entry) continue;
    require(entry.IsMap() && entry["ros__parameters"],
            source + ": entry '" + key + "' has no 'ros__parameters' map");
    try {
      flatten(entry["ros__parameters"], "", source, p);
    } catch (const YAML::Exception& e) {
      throw InputError(source + ": entry '" + key + "': " + e.what());
    }
    found = true;
  }
  require(found, source + ": no entry for node '" + node + "' (nor '/**')");
  return p;
}

void Params::set_override(const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  require(eq != std::string::npos && eq > 0,
          source + " '" + assignment + "': expected NAME=VALUE, e.g. --param replay.speed=4");
  set(assignment.substr(0, eq), assignment.substr(eq + 1), source);
}

void Params::set(const std::string& name, const std::string& value, const std::string& source) {
  values_[name] = Value{value, source};
}

const Params::Value* Params::find(const std::string& name) {
  const auto it = values_.find(name);
  return it == values_.end() ? nullptr : &it->second;
}

std::string Params::get_string(const std::string& name, const std::string& fallback) {
  const Value* v = find(name);
  const std::string out = v ? v->text : fallback;
  declared_[name] = out;
  return out;
}

bool Params::get_bool(const std::string& name, bool fallback) {
  const Value* v = find(name);
  bool out = fallback;
  if (v) {
    if (v->text == "true" || v->text == "True" || v->text == "1")
      out = true;
    else if (v->text == "false" || v->text == "False" || v->text == "0")
      out = false;
    else
      throw InputError(where(name, v->source) + ": expected true or false, got '" + v->text + "'");
  }
  declared_[name] = out ? "true" : "false";
  return out;
}

double Params::get_double(const std::string& name, double fallback, double min, double max) {
  const Value* v = find(name);
  double out = fallback;
  if (v) {
    char* end = nullptr;
    errno = 0;
    out = std::strtod(v->text.c_str(), &end);
    require(!v->text.empty() && end && *end == '\0' && errno == 0 && std::isfinite(out),
            where(name, v->source) + ": expected a finite number, got '" + v->text + "'");
    std::ostringstream range;
    range << "[" << min << ", " << max << "]";
    require(out >= min && out <= max, where(name, v->source) + ": " + v->text + " is outside " + range.str());
  }
  std::ostringstream text;
  text << out;
  declared_[name] = text.str();
  return out;
}

std::int64_t Params::get_int(const std::string& name, std::int64_t fallback, std::int64_t min,
                             std::int64_t max) {
  const Value* v = find(name);
  std::int64_t out = fallback;
  if (v) {
    char* end = nullptr;
    errno = 0;
    const long long parsed = std::strtoll(v->text.c_str(), &end, 10);
    require(!v->text.empty() && end && *end == '\0' && errno == 0,
            where(name, v->source) + ": expected an integer, got '" + v->text + "'");
    out = parsed;
    require(out >= min && out <= max, where(name, v->source) + ": " + v->text + " is outside [" +
                                          std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  declared_[name] = std::to_string(out);
  return out;
}

void Params::check_all_declared() const {
  std::string unknown;
  for (const auto& [name, value] : values_)
    if (!declared_.count(name))
      unknown += (unknown.empty() ? "" : ", ") + name + " (from " + value.source + ")";
  if (unknown.empty()) return;
  std::string known;
  for (const auto& [name, value] : declared_) known += (known.empty() ? "" : ", ") + name;
  throw InputError("unknown parameter(s): " + unknown + "; known: " + known);
}

std::vector<std::string> Params::names() const {
  std::vector<std::string> out;
  for (const auto& [name, value] : values_) out.push_back(name);
  return out;
}

std::vector<std::pair<std::string, std::string>> Params::effective() const {
  return {declared_.begin(), declared_.end()};
}

}  // namespace rehab::components
