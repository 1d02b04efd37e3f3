#include "launch_file.hpp"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>

#include "rehab/core/error.hpp"

namespace rehab::cli {
namespace {

namespace fs = std::filesystem;

fs::path own_bin_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

std::string scalar(const YAML::Node& n, const std::string& where) {
  if (!n.IsScalar()) throw InputError(where + ": must be a single value");
  return n.as<std::string>();
}

void flatten(const YAML::Node& n, const std::string& prefix, const std::string& where,
             std::vector<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = scalar(kv.first, where);
      flatten(kv.second, prefix.empty() ? key : prefix + "." + key, where + "." + key, out);
    }
    return;
  }
  if (!n.IsScalar()) throw InputError(where + ": a parameter value must be a single value");
  out.push_back(prefix + "=" + n.as<std::string>());
}

LaunchFile parse_launch_root(const YAML::Node& root, const std::string& path,
                             std::optional<int> domain_override, const fs::path& bin_dir) {
  if (!root.IsMap()) throw InputError(path + ": must be a map with a 'nodes' list");
  const std::set<std::string> top_keys{"nodes", "domain", "qos_profiles"};
  for (const auto& kv : root) {
    const std::string key = scalar(kv.first, path + ": a field name");
    if (!top_keys.count(key))
      throw InputError(path + ": unknown field '" + key + "' (known: nodes, domain, qos_profiles)");
  }
  std::optional<std::string> domain =
      domain_override ? std::optional<std::string>(std::to_string(*domain_override)) : std::nullopt;
  if (!domain && root["domain"]) {
    const std::string d = scalar(root["domain"], path + ": domain");
    char* end = nullptr;
    const long v = std::strtol(d.c_str(), &end, 10);
    if (d.empty() || *end != '\0' || v < 0 || v > 232)
      throw InputError(path + ": domain: '" + d + "' is not a DDS domain id 0-232");
    domain = d;
  }
  std::optional<std::string> qos;
  if (root["qos_profiles"]) qos = scalar(root["qos_profiles"], path + ": qos_profiles");

  const YAML::Node nodes = root["nodes"];
  if (!nodes) throw InputError(path + ": missing field 'nodes' (a list of nodes to start)");
  if (!nodes.IsSequence() || nodes.size() == 0)
    throw InputError(path + ": nodes: must be a non-empty list of nodes");

  const std::set<std::string> node_keys{"name", "executable", "params", "parameters", "args"};
  LaunchFile out;
  std::set<std::string> names;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const YAML::Node n = nodes[i];
    const std::string where = path + ": nodes[" + std::to_string(i) + "]";
    if (!n.IsMap()) throw InputError(where + ": must be a map (name, executable, ...)");
    for (const auto& kv : n) {
      const std::string key = scalar(kv.first, where + ": a field name");
      if (!node_keys.count(key))
        throw InputError(where + ": unknown field '" + key +
                         "' (known: name, executable, params, parameters, args)");
    }
    NodeEntry e;
    if (!n["executable"]) throw InputError(where + ": missing field 'executable'");
    const std::string exe = scalar(n["executable"], where + ".executable");
    e.name = n["name"] ? scalar(n["name"], where + ".name") : fs::path(exe).filename().string();
    if (e.name.empty()) throw InputError(where + ".name: must not be empty");
    if (!names.insert(e.name).second)
      throw InputError(where + ".name: '" + e.name + "' is the name of an earlier node too");
    const fs::path exe_path = exe.find('/') == std::string::npos ? bin_dir / exe : fs::path(exe);
    if (access(exe_path.c_str(), X_OK) != 0)
      throw InputError(where + ".executable: '" + exe_path.string() + "' is not an executable file" +
                       (exe.find('/') == std::string::npos
                            ? " (a name is looked up next to rehab; give a path for others)"
                            : ""));
    e.executable = exe_path.string();
    if (n["params"]) {
      const std::string params = scalar(n["params"], where + ".params");
      if (!fs::is_regular_file(params)) throw InputError(where + ".params: '" + params + "' is not a file");
      e.args.insert(e.args.end(), {"--params", params});
    }
    if (domain) e.args.insert(e.args.end(), {"--domain", *domain});
    if (qos) e.args.insert(e.args.end(), {"--qos-profiles", *qos});
    if (n["parameters"]) {
      if (!n["parameters"].IsMap()) throw InputError(where + ".parameters: must be a map of name: value");
      std::vector<std::string> assignments;
      flatten(n["parameters"], "", where + ".parameters", assignments);
      for (const std::string& a : assignments) e.args.insert(e.args.end(), {"--param", a});
    }
    if (n["args"]) {
      if (!n["args"].IsSequence()) throw InputError(where + ".args: must be a list of strings");
      for (std::size_t k = 0; k < n["args"].size(); ++k)
        e.args.push_back(scalar(n["args"][k], where + ".args[" + std::to_string(k) + "]"));
    }
    out.nodes.push_back(std::move(e));
  }
  return out;
}

}  // namespace

LaunchFile parse_launch_file(const std::string& path, std::optional<int> domain_override) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the launch file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_launch_text(text.str(), path, domain_override, own_bin_dir());
}

LaunchFile parse_launch_text(const std::string& text, const std::string& path,
                             std::optional<int> domain_override, const std::filesystem::path& bin_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": not valid YAML: " + e.what());
  }
  try {
    return parse_launch_root(root, path, domain_override, bin_dir);
  } catch (const YAML::Exception& e) {
    // A yaml-cpp conversion the checks above did not foresee still names the file.
    throw InputError(path + ": " + e.what());
  }
}

}  // namespace rehab::cli
