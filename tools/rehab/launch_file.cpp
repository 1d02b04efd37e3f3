#include "launch_file.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "rehab/components/params.hpp"
#include "rehab/components/yaml_fields.hpp"
#include "rehab/core/error.hpp"

#ifndef REHAB_COMPONENTS_CONFIG_DIR
#error "REHAB_COMPONENTS_CONFIG_DIR must be defined (components/config)"
#endif

namespace rehab::cli {
namespace {

namespace fs = std::filesystem;
using components::check_fields;
using components::flatten_parameters;
using components::yaml_integer;
using components::yaml_scalar;

fs::path own_bin_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

std::string ipv4(const YAML::Node& n, const std::string& where) {
  const std::string text = yaml_scalar(n, where);
  in_addr parsed{};
  if (inet_pton(AF_INET, text.c_str(), &parsed) != 1)
    throw InputError(where + ": '" + text + "' is not an IPv4 address");
  return text;
}

// The component's own node name and params file: rehab-actuator-bridge -> actuator_bridge, with the
// defaults file that names every parameter it has; nullopt for any other program (nothing to check against).
std::optional<std::pair<std::string, fs::path>> component_of(const std::string& executable) {
  std::string base = fs::path(executable).filename().string();
  if (base.rfind("rehab-", 0) != 0) return std::nullopt;
  std::string node = base.substr(6);
  for (char& c : node)
    if (c == '-') c = '_';
  const fs::path defaults = fs::path(REHAB_COMPONENTS_CONFIG_DIR) / (node + ".params.yaml");
  if (!fs::is_regular_file(defaults)) return std::nullopt;
  return std::make_pair(node, defaults);
}

void check_names_known(const std::vector<std::string>& names, const std::set<std::string>& known,
                       const std::string& program, const fs::path& defaults, const std::string& where) {
  for (const std::string& name : names)
    if (!known.count(name))
      throw InputError(where + ": '" + name + "' is not a parameter of " + program +
                       " (its parameters: " + defaults.string() + ")");
}

std::vector<HostEntry> parse_hosts(const YAML::Node& hosts, const std::string& path, bool server_mode) {
  if (!hosts.IsMap() || hosts.size() == 0)
    throw InputError(path + ": hosts: must be a non-empty map of host name to {address: ...}");
  std::vector<HostEntry> out;
  std::set<int> ids;
  std::set<std::string> addresses;
  for (const auto& kv : hosts) {
    HostEntry h;
    h.name = yaml_scalar(kv.first, path + ": hosts: a host name");
    const std::string where = path + ": hosts." + h.name;
    if (h.name.empty() || h.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                   "0123456789_-") != std::string::npos)
      throw InputError(where + ": a host name is letters, digits, '_' and '-'");
    const YAML::Node n = kv.second;
    if (!n.IsMap()) throw InputError(where + ": must be a map (address, interface, discovery_server)");
    check_fields(n, {"address", "interface", "discovery_server"}, where);
    if (!n["address"])
      throw InputError(where + ": missing field 'address' (its IPv4 address on the rig network)");
    h.address = ipv4(n["address"], where + ".address");
    if (!addresses.insert(h.address).second)
      throw InputError(where + ".address: " + h.address + " is the address of an earlier host too");
    h.interface = h.address;
    if (n["interface"])
      h.interface = yaml_scalar(n["interface"], where + ".interface") == "any"
                        ? "any"
                        : ipv4(n["interface"], where + ".interface");
    if (n["discovery_server"]) {
      if (!server_mode)
        throw InputError(where +
                         ".discovery_server: the file's discovery mode is multicast (set discovery: "
                         "{mode: server} to use discovery servers)");
      h.discovery_server = yaml_integer(n["discovery_server"], where + ".discovery_server", 0, 255);
      if (!ids.insert(*h.discovery_server).second)
        throw InputError(where + ".discovery_server: id " + std::to_string(*h.discovery_server) +
                         " is an earlier host's server id too");
    }
    out.push_back(std::move(h));
  }
  if (server_mode && ids.empty())
    throw InputError(path +
                     ": hosts: discovery mode server, but no host has a discovery_server (give one "
                     "host discovery_server: 0, and a second one 1 as the backup)");
  return out;
}

// The host of a node entry (`host` field) checked against the file's hosts: nullptr in a one-host file.
const HostEntry* host_of(const YAML::Node& n, const std::string& where, const LaunchFile& out,
                         const std::map<std::string, const HostEntry*>& host_by_name,
                         std::string& host_name) {
  if (n["host"]) {
    host_name = yaml_scalar(n["host"], where + ".host");
    if (out.hosts.empty())
      throw InputError(where + ".host: '" + host_name + "' but the file has no 'hosts' map naming it");
    const auto it = host_by_name.find(host_name);
    if (it == host_by_name.end()) {
      std::string known;
      for (const HostEntry& h : out.hosts) known += (known.empty() ? "" : ", ") + h.name;
      throw InputError(where + ".host: '" + host_name + "' is not in hosts (" + known + ")");
    }
    return it->second;
  }
  if (!out.hosts.empty())
    throw InputError(where + ": missing field 'host' (the file has hosts: every node names its host)");
  return nullptr;
}

// A `container:` entry: the components it lists in one rehab-rig process (docs/COMPONENTS.md
// "Composition"), each with its own params file and parameters, checked as a component's own entry is;
// every component name is a node name of the file (two nodes of one name would take the same commands).
//   - name: rig
//     container:
//       - {name: mapper, parameters: {model: {file: out/model.yaml}}}
//       - {name: actuator_bridge, params: components/config/actuator_bridge.params.yaml}
template <class NetworkArgs>
NodeEntry parse_container(const YAML::Node& n, const std::string& where, std::set<std::string>& names,
                          const fs::path& bin_dir, const std::optional<std::string>& domain,
                          const std::optional<std::string>& qos, const LaunchFile& out,
                          const std::map<std::string, const HostEntry*>& host_by_name,
                          const NetworkArgs& network_args) {
  check_fields(n, {"name", "container", "host", "respawn"}, where);
  NodeEntry e;
  e.name = n["name"] ? yaml_scalar(n["name"], where + ".name") : "rig";
  if (e.name.empty()) throw InputError(where + ".name: must not be empty");
  if (!names.insert(e.name).second)
    throw InputError(where + ".name: '" + e.name + "' is the name of an earlier node too");
  const HostEntry* host = host_of(n, where, out, host_by_name, e.host);
  const fs::path exe_path = bin_dir / "rehab-rig";
  if (access(exe_path.c_str(), X_OK) != 0)
    throw InputError(where + ".container: '" + exe_path.string() + "' (rehab-rig) is not an executable file");
  e.executable = exe_path.string();
  const YAML::Node list = n["container"];
  if (!list.IsSequence() || list.size() == 0)
    throw InputError(where + ".container: must be a non-empty list of components ({name: mapper, ...})");
  if (domain) e.args.insert(e.args.end(), {"--domain", *domain});
  if (qos) e.args.insert(e.args.end(), {"--qos-profiles", *qos});
  for (std::size_t k = 0; k < list.size(); ++k) {
    const YAML::Node c = list[k];
    const std::string at = where + ".container[" + std::to_string(k) + "]";
    if (!c.IsMap()) throw InputError(at + ": must be a map (name, params, parameters)");
    check_fields(c, {"name", "params", "parameters"}, at);
    if (!c["name"])
      throw InputError(at + ": missing field 'name' (sensor_bridge, mapper, actuator_bridge, ...)");
    const std::string name = yaml_scalar(c["name"], at + ".name");
    std::string program = "rehab-" + name;
    for (char& ch : program)
      if (ch == '_') ch = '-';
    const auto component = component_of(program);
    if (!component || component->first != name)
      throw InputError(
          at + ".name: '" + name +
          "' is not a component of the rig (sensor_bridge, mapper, actuator_bridge, calibration, "
          "console)");
    if (!names.insert(name).second)
      throw InputError(at + ".name: '" + name + "' is the name of an earlier node too");
    std::set<std::string> known;
    for (const std::string& p : components::Params::from_yaml_file(component->second.string(), name).names())
      known.insert(p);
    e.args.insert(e.args.end(), {"--component", name});
    if (c["params"]) {
      const std::string params = yaml_scalar(c["params"], at + ".params");
      if (!fs::is_regular_file(params)) throw InputError(at + ".params: '" + params + "' is not a file");
      try {
        check_names_known(components::Params::from_yaml_file(params, name).names(), known, program,
                          component->second, params);
      } catch (const InputError& err) {
        throw InputError(at + ".params: " + err.what());
      }
      e.args.insert(e.args.end(), {"--params-file", name + "=" + params});
    }
    if (host) {
      const std::vector<std::string> a = network_args(*host);  // "--param", "NAME=VALUE" pairs
      for (std::size_t i = 0; i + 1 < a.size(); i += 2)
        e.args.insert(e.args.end(), {"--param", name + ":" + a[i + 1]});
    }
    if (c["parameters"]) {
      if (!c["parameters"].IsMap()) throw InputError(at + ".parameters: must be a map of name: value");
      std::vector<std::string> assignments;
      flatten_parameters(c["parameters"], "", at + ".parameters", assignments);
      std::vector<std::string> set_names;
      for (const std::string& a : assignments) {
        e.args.insert(e.args.end(), {"--param", name + ":" + a});
        set_names.push_back(a.substr(0, a.find('=')));
      }
      check_names_known(set_names, known, program, component->second, at + ".parameters");
    }
  }
  if (n["respawn"]) {
    const std::string r = yaml_scalar(n["respawn"], where + ".respawn");
    if (r != "true" && r != "false") throw InputError(where + ".respawn: '" + r + "' is not true or false");
    e.respawn = r == "true";
  }
  return e;
}

LaunchFile parse_launch_root(const YAML::Node& root, const std::string& path,
                             std::optional<int> domain_override, const fs::path& bin_dir) {
  if (!root.IsMap()) throw InputError(path + ": must be a map with a 'nodes' list");
  check_fields(root, {"nodes", "domain", "qos_profiles", "hosts", "discovery"}, path);
  std::optional<std::string> domain =
      domain_override ? std::optional<std::string>(std::to_string(*domain_override)) : std::nullopt;
  if (!domain && root["domain"]) {
    const std::string d = yaml_scalar(root["domain"], path + ": domain");
    char* end = nullptr;
    const long v = std::strtol(d.c_str(), &end, 10);
    if (d.empty() || *end != '\0' || v < 0 || v > 232)
      throw InputError(path + ": domain: '" + d + "' is not a DDS domain id 0-232");
    domain = d;
  }
  std::optional<std::string> qos;
  if (root["qos_profiles"]) qos = yaml_scalar(root["qos_profiles"], path + ": qos_profiles");
  if (qos && !fs::is_regular_file(*qos))
    throw InputError(path + ": qos_profiles: '" + *qos + "' is not a file");

  LaunchFile out;
  if (root["discovery"]) {
    if (!root["hosts"]) throw InputError(path + ": discovery: needs a 'hosts' map (discovery across hosts)");
    const YAML::Node d = root["discovery"];
    if (!d.IsMap()) throw InputError(path + ": discovery: must be a map (mode, port)");
    check_fields(d, {"mode", "port"}, path + ": discovery");
    if (d["mode"]) out.discovery = yaml_scalar(d["mode"], path + ": discovery.mode");
    if (out.discovery != "multicast" && out.discovery != "server")
      throw InputError(path + ": discovery.mode: '" + out.discovery + "' is neither multicast nor server");
    if (d["port"]) out.discovery_port = yaml_integer(d["port"], path + ": discovery.port", 1, 65535);
  }
  const bool server_mode = out.discovery == "server";
  if (root["hosts"]) out.hosts = parse_hosts(root["hosts"], path, server_mode);
  std::map<std::string, const HostEntry*> host_by_name;
  for (const HostEntry& h : out.hosts) host_by_name[h.name] = &h;

  // What every node of a host gets so that DDS finds the others (before the node's own parameters, which
  // win): the profile of the discovery mode, the host's allow-list, the servers' locators by id.
  std::string servers;
  if (server_mode) {
    std::map<int, std::string> by_id;
    for (const HostEntry& h : out.hosts)
      if (h.discovery_server)
        by_id[*h.discovery_server] = h.address + ":" + std::to_string(out.discovery_port);
    for (int id = 0; id <= by_id.rbegin()->first; ++id)
      servers += (id ? ";" : "") + (by_id.count(id) ? by_id[id] : std::string());
  }
  const auto network_args = [&](const HostEntry& h) {
    std::vector<std::string> a{
        "--param", std::string("dds.participant_profile=") + (server_mode ? "rehab_lan_ds" : "rehab_lan")};
    if (h.interface != "any") a.insert(a.end(), {"--param", "dds.interfaces=" + h.interface});
    if (server_mode) a.insert(a.end(), {"--param", "dds.discovery_servers=" + servers});
    return a;
  };

  const YAML::Node nodes = root["nodes"];
  if (!nodes) throw InputError(path + ": missing field 'nodes' (a list of nodes to start)");
  if (!nodes.IsSequence() || nodes.size() == 0)
    throw InputError(path + ": nodes: must be a non-empty list of nodes");

  std::set<std::string> names;
  std::vector<NodeEntry> listed;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const YAML::Node n = nodes[i];
    const std::string where = path + ": nodes[" + std::to_string(i) + "]";
    if (!n.IsMap()) throw InputError(where + ": must be a map (name, executable, ...)");
    if (n["container"]) {
      listed.push_back(
          parse_container(n, where, names, bin_dir, domain, qos, out, host_by_name, network_args));
      continue;
    }
    check_fields(n, {"name", "executable", "params", "parameters", "args", "host", "respawn", "container"},
                 where);
    NodeEntry e;
    if (!n["executable"])
      throw InputError(where + ": missing field 'executable' (or 'container': components in one process)");
    const std::string exe = yaml_scalar(n["executable"], where + ".executable");
    e.name = n["name"] ? yaml_scalar(n["name"], where + ".name") : fs::path(exe).filename().string();
    if (e.name.empty()) throw InputError(where + ".name: must not be empty");
    if (!names.insert(e.name).second)
      throw InputError(where + ".name: '" + e.name + "' is the name of an earlier node too");
    const HostEntry* host = nullptr;
    if (n["host"]) {
      e.host = yaml_scalar(n["host"], where + ".host");
      if (out.hosts.empty())
        throw InputError(where + ".host: '" + e.host + "' but the file has no 'hosts' map naming it");
      if (!host_by_name.count(e.host)) {
        std::string known;
        for (const HostEntry& h : out.hosts) known += (known.empty() ? "" : ", ") + h.name;
        throw InputError(where + ".host: '" + e.host + "' is not in hosts (" + known + ")");
      }
      host = host_by_name[e.host];
    } else if (!out.hosts.empty()) {
      throw InputError(where + ": missing field 'host' (the file has hosts: every node names its host)");
    }
    const fs::path exe_path = exe.find('/') == std::string::npos ? bin_dir / exe : fs::path(exe);
    if (access(exe_path.c_str(), X_OK) != 0)
      throw InputError(where + ".executable: '" + exe_path.string() + "' is not an executable file" +
                       (exe.find('/') == std::string::npos
                            ? " (a name is looked up next to rehab; give a path for others)"
                            : ""));
    e.executable = exe_path.string();
    const auto component = component_of(e.executable);
    std::set<std::string> known;
    if (component)
      for (const std::string& name :
           components::Params::from_yaml_file(component->second.string(), component->first).names())
        known.insert(name);
    if (n["params"]) {
      const std::string params = yaml_scalar(n["params"], where + ".params");
      if (!fs::is_regular_file(params)) throw InputError(where + ".params: '" + params + "' is not a file");
      if (component) {
        try {
          check_names_known(components::Params::from_yaml_file(params, component->first).names(), known,
                            fs::path(exe).filename().string(), component->second, params);
        } catch (const InputError& err) {
          throw InputError(where + ".params: " + err.what());
        }
      }
      e.args.insert(e.args.end(), {"--params", params});
    }
    if (domain) e.args.insert(e.args.end(), {"--domain", *domain});
    if (qos) e.args.insert(e.args.end(), {"--qos-profiles", *qos});
    if (host) {
      const std::vector<std::string> a = network_args(*host);
      e.args.insert(e.args.end(), a.begin(), a.end());
    }
    if (n["parameters"]) {
      if (!n["parameters"].IsMap()) throw InputError(where + ".parameters: must be a map of name: value");
      std::vector<std::string> assignments;
      flatten_parameters(n["parameters"], "", where + ".parameters", assignments);
      std::vector<std::string> set_names;
      for (const std::string& a : assignments) {
        e.args.insert(e.args.end(), {"--param", a});
        set_names.push_back(a.substr(0, a.find('=')));
      }
      if (component)
        check_names_known(set_names, known, fs::path(exe).filename().string(), component->second,
                          where + ".parameters");
    }
    if (n["args"]) {
      if (!n["args"].IsSequence()) throw InputError(where + ".args: must be a list of strings");
      for (std::size_t k = 0; k < n["args"].size(); ++k)
        e.args.push_back(yaml_scalar(n["args"][k], where + ".args[" + std::to_string(k) + "]"));
    }
    if (n["respawn"]) {
      const std::string r = yaml_scalar(n["respawn"], where + ".respawn");
      if (r != "true" && r != "false") throw InputError(where + ".respawn: '" + r + "' is not true or false");
      e.respawn = r == "true";
    }
    listed.push_back(std::move(e));
  }

  // A host's discovery server starts before its nodes, and is started again when it exits: the session
  // runs on without it (the other server, endpoints matched already) and it relearns every client.
  for (const HostEntry& h : out.hosts) {
    if (!h.discovery_server) continue;
    NodeEntry s;
    s.name = "discovery_server_" + std::to_string(*h.discovery_server);
    if (!names.insert(s.name).second)
      throw InputError(path + ": hosts." + h.name + ".discovery_server: its node name '" + s.name +
                       "' is the name of a node too");
    // `rehab discovery-server` (cmd_discovery_server.cpp), beside this `rehab`: the host's allow-list applies
    // to the server as to the nodes.
    s.executable = (bin_dir / "rehab").string();
    s.args = {"discovery-server", "--id",   std::to_string(*h.discovery_server), "--address",
              h.address,          "--port", std::to_string(out.discovery_port)};
    if (h.interface != "any") s.args.insert(s.args.end(), {"--interfaces", h.interface});
    if (qos) s.args.insert(s.args.end(), {"--qos-profiles", *qos});
    s.host = h.name;
    s.respawn = true;
    out.nodes.push_back(std::move(s));
  }
  out.nodes.insert(out.nodes.end(), listed.begin(), listed.end());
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

namespace rehab::cli {

std::set<std::string> local_ipv4_addresses() {
  std::set<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = {};
    if (inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr, text, sizeof text))
      out.insert(text);
  }
  freeifaddrs(list);
  return out;
}

std::vector<NodeEntry> nodes_of_host(const LaunchFile& file, const std::optional<std::string>& host,
                                     const std::string& path) {
  std::string known;
  for (const HostEntry& h : file.hosts) known += (known.empty() ? "" : ", ") + h.name;
  if (file.hosts.empty()) {
    if (host) throw InputError(path + ": --host " + *host + ": the file has no 'hosts' map (one computer)");
    return file.nodes;
  }
  if (!host)
    throw InputError(path + ": the file names hosts (" + known + "): give --host NAME, the computer this is");
  std::vector<NodeEntry> out;
  bool found = false;
  for (const HostEntry& h : file.hosts) found = found || h.name == *host;
  if (!found) throw InputError(path + ": --host " + *host + ": not in hosts (" + known + ")");
  for (const NodeEntry& n : file.nodes)
    if (n.host == *host) out.push_back(n);
  if (out.empty()) throw InputError(path + ": --host " + *host + ": no node runs on it");
  return out;
}

}  // namespace rehab::cli
