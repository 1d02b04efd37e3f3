// The launch file of `rehab launch` (docs/CLI.md § rehab launch): which component processes to start, with
// which arguments, and for a rig of several computers on which host each runs and how the hosts discover
// each other (docs/DEPLOYMENT.md). Parsing and checking only; cmd_launch.cpp starts and watches the
// processes.
//
//   const LaunchFile file = parse_launch_file("tools/launch/three_hosts.launch.yaml", std::nullopt);
//   for (const NodeEntry& n : nodes_of_host(file, "control")) ...   // n.executable resolved, n.args ready
//
// Every fault is an InputError naming the file and the field (nodes[1].executable: ...,
// hosts.control.address:
// ...): unknown fields, a node on a host the file does not name, an executable that is not there, a params
// file that does not load or sets a name the component does not have (rehab-<node> components, checked
// against their own components/config/<node>.params.yaml), the same for `parameters`.
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace rehab::cli {

struct NodeEntry {
  std::string name;
  std::string executable;  // resolved path
  std::vector<std::string> args;
  std::string host;  // empty in a one-host file
  // Started again when it exits, and its exit never stops the others (field `respawn: true`; the discovery
  // servers; the console): the session does not need it.
  bool respawn = false;
};

// One computer of the rig (the file's `hosts` map).
struct HostEntry {
  std::string name;
  std::string address;                  // its IPv4 address on the rig network
  std::string interface;                // the DDS allow-list (dds.interfaces); default `address`; "any": none
  std::optional<int> discovery_server;  // the id of the discovery server it runs (discovery mode server)
};

struct LaunchFile {
  std::vector<HostEntry> hosts;         // empty: every node runs on the computer `rehab launch` runs on
  std::string discovery = "multicast";  // or "server" (hosts only)
  int discovery_port = 11811;
  std::vector<NodeEntry> nodes;  // in start order; a host's discovery server first among its nodes
};

// `domain_override` (--domain) wins over the file's `domain`. A bare executable name is looked up next to
// the running `rehab`.
LaunchFile parse_launch_file(const std::string& path, std::optional<int> domain_override);

// The same from the file's text; `path` names it in messages, `bin_dir` is where bare executable names are.
LaunchFile parse_launch_text(const std::string& text, const std::string& path,
                             std::optional<int> domain_override, const std::filesystem::path& bin_dir);

// The nodes `rehab launch --host NAME` starts. An unknown host, a host given for a one-host file, or none
// for a file with hosts, is an InputError naming `path`.
std::vector<NodeEntry> nodes_of_host(const LaunchFile& file, const std::optional<std::string>& host,
                                     const std::string& path);

// The IPv4 addresses of this computer's interfaces (of this network namespace): `--host` and
// `rehab discovery-server` check that an address is this computer's before they start anything.
std::set<std::string> local_ipv4_addresses();

}  // namespace rehab::cli
