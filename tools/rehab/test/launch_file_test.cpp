// The launch-file parser of `rehab launch` (launch_file.hpp): nodes and their arguments, faults named by
// field.
#include "launch_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "rehab/core/error.hpp"

namespace rehab::cli {
namespace {

namespace fs = std::filesystem;

// A folder with stand-ins for the component executables a launch file names.
fs::path bin_dir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("rehab-launch-file-test-" + std::to_string(::getpid()));
    fs::create_directories(d);
    for (const char* name : {"rehab-mapper", "rehab-actuator-bridge", "rehab-sensor-bridge", "rehab-rig"}) {
      std::ofstream(d / name) << "#!/bin/sh\n";
      fs::permissions(d / name, fs::perms::owner_all);
    }
    return d;
  }();
  return dir;
}

std::string error_of(const std::string& text) {
  try {
    parse_launch_text(text, "x.launch.yaml", std::nullopt, bin_dir());
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(LaunchFile, NodesArgumentsAndDomainOverride) {
  const std::string text =
      "domain: 7\n"
      "nodes:\n"
      "  - name: mapper\n"
      "    executable: rehab-mapper\n"
      "    args: [--model, out/model.yaml]\n"
      "  - executable: rehab-actuator-bridge\n"
      "    parameters: {sim: {initial: {hip_deg: 30}}}\n";
  const LaunchFile file = parse_launch_text(text, "x.launch.yaml", 9, bin_dir());
  ASSERT_EQ(file.nodes.size(), 2u);
  EXPECT_EQ(file.nodes[0].name, "mapper");
  EXPECT_EQ(file.nodes[0].executable, (bin_dir() / "rehab-mapper").string());
  EXPECT_EQ(file.nodes[0].args, (std::vector<std::string>{"--domain", "9", "--model", "out/model.yaml"}));
  EXPECT_EQ(file.nodes[1].name, "rehab-actuator-bridge");
  EXPECT_EQ(file.nodes[1].args,
            (std::vector<std::string>{"--domain", "9", "--param", "sim.initial.hip_deg=30"}));
}

// Found by the fuzz target: a YAML complex key was yaml-cpp's "bad conversion" without the file's name.
TEST(LaunchFile, AFieldNameThatIsNotASingleValueIsNamed) {
  EXPECT_EQ(error_of("? [a, b]\n: 1\nnodes: [{executable: rehab-mapper}]\n"),
            "x.launch.yaml: a field name: must be a single value");
  EXPECT_EQ(error_of("nodes:\n  - executable: rehab-mapper\n    ? {a: 1}\n    : 2\n"),
            "x.launch.yaml: nodes[0]: a field name: must be a single value");
}

TEST(LaunchFile, FaultsNameTheField) {
  EXPECT_EQ(error_of("nodes: [\n").rfind("x.launch.yaml: not valid YAML: ", 0), 0u);
  EXPECT_EQ(error_of("nodes: []\n"), "x.launch.yaml: nodes: must be a non-empty list of nodes");
  EXPECT_EQ(error_of("domain: 300\nnodes: [{executable: rehab-mapper}]\n"),
            "x.launch.yaml: domain: '300' is not a DDS domain id 0-232");
  EXPECT_NE(error_of("nodes: [{executable: rehab-nothing}]\n").find("nodes[0].executable: "),
            std::string::npos);
  EXPECT_EQ(error_of("nodes: [{executable: rehab-mapper}, {executable: rehab-mapper}]\n"),
            "x.launch.yaml: nodes[1].name: 'rehab-mapper' is the name of an earlier node too");
}

// A node the session does not need (the console) is started again instead of stopping the others.
TEST(LaunchFile, RespawnIsTrueOrFalse) {
  const LaunchFile file = parse_launch_text(
      "nodes:\n  - {executable: rehab-mapper, respawn: true}\n  - {executable: rehab-sensor-bridge}\n",
      "x.launch.yaml", std::nullopt, bin_dir());
  EXPECT_TRUE(file.nodes[0].respawn);
  EXPECT_FALSE(file.nodes[1].respawn);
  EXPECT_EQ(error_of("nodes: [{executable: rehab-mapper, respawn: often}]\n"),
            "x.launch.yaml: nodes[0].respawn: 'often' is not true or false");
}

const std::string kHosts =
    "domain: 7\n"
    "hosts:\n"
    "  sensor: {address: 10.0.0.1}\n"
    "  control: {address: 10.0.0.2, interface: any}\n"
    "  actuator: {address: 10.0.0.3}\n";

TEST(LaunchFile, HostsGiveEachNodeItsHostsNetwork) {
  const LaunchFile file =
      parse_launch_text(kHosts +
                            "nodes:\n"
                            "  - {name: mapper, host: control, executable: rehab-mapper}\n"
                            "  - {host: sensor, executable: rehab-sensor-bridge,\n"
                            "     parameters: {replay: {speed: 2}}}\n",
                        "x.launch.yaml", std::nullopt, bin_dir());
  ASSERT_EQ(file.hosts.size(), 3u);
  EXPECT_EQ(file.discovery, "multicast");
  EXPECT_EQ(file.nodes[0].host, "control");
  EXPECT_EQ(file.nodes[0].args,
            (std::vector<std::string>{"--domain", "7", "--param", "dds.participant_profile=rehab_lan"}));
  // The host's allow-list before the node's own parameters (which win).
  EXPECT_EQ(file.nodes[1].args,
            (std::vector<std::string>{"--domain", "7", "--param", "dds.participant_profile=rehab_lan",
                                      "--param", "dds.interfaces=10.0.0.1", "--param", "replay.speed=2"}));
  EXPECT_EQ(nodes_of_host(file, "sensor", "x").size(), 1u);
  EXPECT_EQ(nodes_of_host(file, "sensor", "x")[0].name, "rehab-sensor-bridge");
}

TEST(LaunchFile, DiscoveryServersAreNodesOfTheirHostsAndEveryNodeKnowsThem) {
  const fs::path rehab = bin_dir() / "rehab";
  std::ofstream(rehab) << "#!/bin/sh\n";
  fs::permissions(rehab, fs::perms::owner_all);
  const LaunchFile file = parse_launch_text(
      "discovery: {mode: server, port: 11900}\n"
      "hosts:\n"
      "  control: {address: 10.0.0.2, discovery_server: 0}\n"
      "  actuator: {address: 10.0.0.3, discovery_server: 1}\n"
      "  sensor: {address: 10.0.0.1}\n"
      "nodes: [{name: actuator_bridge, host: actuator, executable: rehab-actuator-bridge}]\n",
      "x.launch.yaml", std::nullopt, bin_dir());
  const std::vector<NodeEntry> actuator = nodes_of_host(file, "actuator", "x");
  ASSERT_EQ(actuator.size(), 2u);
  EXPECT_EQ(actuator[0].name, "discovery_server_1");
  EXPECT_TRUE(actuator[0].respawn);
  EXPECT_EQ(actuator[0].executable, rehab.string());
  EXPECT_EQ(actuator[0].args,
            (std::vector<std::string>{"discovery-server", "--id", "1", "--address", "10.0.0.3", "--port",
                                      "11900", "--interfaces", "10.0.0.3"}));
  EXPECT_EQ(actuator[1].args,
            (std::vector<std::string>{"--param", "dds.participant_profile=rehab_lan_ds", "--param",
                                      "dds.interfaces=10.0.0.3", "--param",
                                      "dds.discovery_servers=10.0.0.2:11900;10.0.0.3:11900"}));
  EXPECT_FALSE(actuator[1].respawn);
}

TEST(LaunchFile, HostFaultsNameTheField) {
  const std::string node = "nodes: [{host: control, executable: rehab-mapper}]\n";
  EXPECT_EQ(error_of(node),
            "x.launch.yaml: nodes[0].host: 'control' but the file has no 'hosts' map naming it");
  EXPECT_EQ(error_of(kHosts + "nodes: [{host: kitchen, executable: rehab-mapper}]\n"),
            "x.launch.yaml: nodes[0].host: 'kitchen' is not in hosts (sensor, control, actuator)");
  EXPECT_EQ(error_of(kHosts + "nodes: [{executable: rehab-mapper}]\n"),
            "x.launch.yaml: nodes[0]: missing field 'host' (the file has hosts: every node names its host)");
  EXPECT_EQ(error_of("hosts: {a: {address: 10.0.0.256}}\n" + node),
            "x.launch.yaml: hosts.a.address: '10.0.0.256' is not an IPv4 address");
  EXPECT_EQ(error_of("hosts: {a: {address: 10.0.0.1}, b: {address: 10.0.0.1}}\n" + node),
            "x.launch.yaml: hosts.b.address: 10.0.0.1 is the address of an earlier host too");
  EXPECT_EQ(error_of("hosts: {a: {address: 10.0.0.1, discovery_server: 0}}\n" + node),
            "x.launch.yaml: hosts.a.discovery_server: the file's discovery mode is multicast (set discovery: "
            "{mode: server} to use discovery servers)");
  EXPECT_EQ(error_of("discovery: {mode: server}\nhosts: {a: {address: 10.0.0.1}}\n" + node)
                .rfind("x.launch.yaml: hosts: discovery mode server, but no host has a discovery_server", 0),
            0u);
  EXPECT_EQ(error_of("discovery: {mode: broadcast}\nhosts: {a: {address: 10.0.0.1}}\n" + node),
            "x.launch.yaml: discovery.mode: 'broadcast' is neither multicast nor server");
  EXPECT_EQ(error_of("discovery: {mode: server}\n" + node),
            "x.launch.yaml: discovery: needs a 'hosts' map (discovery across hosts)");
  EXPECT_EQ(error_of("hosts: {a: {address: 10.0.0.1, port: 1}}\n" + node),
            "x.launch.yaml: hosts.a: unknown field 'port' (known: address, discovery_server, interface)");
}

TEST(LaunchFile, HostSelection) {
  const LaunchFile file = parse_launch_text(kHosts + "nodes: [{host: control, executable: rehab-mapper}]\n",
                                            "x.launch.yaml", std::nullopt, bin_dir());
  const auto error = [&](const std::optional<std::string>& host) {
    try {
      nodes_of_host(file, host, "x.launch.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(error(std::nullopt),
            "x.launch.yaml: the file names hosts (sensor, control, actuator): give --host NAME, the computer "
            "this is");
  EXPECT_EQ(error("kitchen"), "x.launch.yaml: --host kitchen: not in hosts (sensor, control, actuator)");
  EXPECT_EQ(error("sensor"), "x.launch.yaml: --host sensor: no node runs on it");
  const LaunchFile one =
      parse_launch_text("nodes: [{executable: rehab-mapper}]\n", "y.launch.yaml", std::nullopt, bin_dir());
  EXPECT_THROW(nodes_of_host(one, std::string("control"), "y.launch.yaml"), InputError);
  EXPECT_EQ(nodes_of_host(one, std::nullopt, "y.launch.yaml").size(), 1u);
}

// The parameter names of a rehab component are checked against its own params file.
TEST(LaunchFile, ParameterNamesAreTheComponentsOwn) {
  EXPECT_NE(error_of("nodes: [{executable: rehab-mapper, parameters: {modle: {file: m.yaml}}}]\n")
                .find("x.launch.yaml: nodes[0].parameters: 'modle.file' is not a parameter of rehab-mapper"),
            std::string::npos);
  const fs::path params = bin_dir() / "bad.params.yaml";
  std::ofstream(params) << "mapper:\n  ros__parameters:\n    mode: paper\n    speed: 2\n";
  EXPECT_NE(error_of("nodes: [{executable: rehab-mapper, params: " + params.string() + "}]\n")
                .find("nodes[0].params: " + params.string() + ": 'speed' is not a parameter of rehab-mapper"),
            std::string::npos);
  std::ofstream(params) << "sensor_bridge:\n  ros__parameters: {}\n";
  EXPECT_NE(error_of("nodes: [{executable: rehab-mapper, params: " + params.string() + "}]\n")
                .find("no entry for node 'mapper'"),
            std::string::npos);
  // The shipped params files pass.
  EXPECT_EQ(
      error_of("nodes: [{executable: rehab-mapper, params: " + std::string(REHAB_COMPONENTS_CONFIG_DIR) +
               "/mapper.params.yaml, parameters: {dds: {interfaces: 10.0.0.2}}}]\n"),
      "(accepted)");
}

// A container entry: one rehab-rig process, each component with its own params file and parameters, in
// order, the file's domain for all; with hosts, each component gets its host's network parameters.
TEST(LaunchFile, AContainerIsOneRehabRigWithEachComponentsOwnArguments) {
  const LaunchFile file = parse_launch_text(
      "domain: 7\n"
      "nodes:\n"
      "  - name: rig\n"
      "    container:\n"
      "      - {name: mapper, parameters: {model: {file: out/model.yaml}}}\n"
      "      - {name: actuator_bridge}\n"
      "  - {executable: rehab-sensor-bridge, parameters: {replay: {loop: true}}}\n",
      "x.launch.yaml", std::nullopt, bin_dir());
  ASSERT_EQ(file.nodes.size(), 2u);
  EXPECT_EQ(file.nodes[0].name, "rig");
  EXPECT_EQ(file.nodes[0].executable, (bin_dir() / "rehab-rig").string());
  EXPECT_EQ(file.nodes[0].args,
            (std::vector<std::string>{"--domain", "7", "--component", "mapper", "--param",
                                      "mapper:model.file=out/model.yaml", "--component", "actuator_bridge"}));
  EXPECT_FALSE(file.nodes[0].respawn);

  const LaunchFile hosts =
      parse_launch_text(kHosts + "nodes: [{name: rig, host: sensor, container: [{name: mapper}]}]\n",
                        "h.launch.yaml", std::nullopt, bin_dir());
  ASSERT_EQ(hosts.nodes.size(), 1u);
  EXPECT_EQ(hosts.nodes[0].host, "sensor");
  const std::vector<std::string>& a = hosts.nodes[0].args;
  EXPECT_NE(std::find(a.begin(), a.end(), "mapper:dds.participant_profile=rehab_lan"), a.end());
  EXPECT_NE(std::find(a.begin(), a.end(), "mapper:dds.interfaces=10.0.0.1"), a.end());
}

TEST(LaunchFile, ContainerFaultsNameTheField) {
  EXPECT_NE(error_of("nodes: [{name: rig, container: []}]\n").find("nodes[0].container: must be a non-empty"),
            std::string::npos);
  EXPECT_NE(error_of("nodes: [{name: rig, container: [{name: mappr}]}]\n")
                .find("nodes[0].container[0].name: 'mappr' is not a component"),
            std::string::npos);
  EXPECT_NE(error_of("nodes: [{name: rig, container: [{params: x.yaml}]}]\n")
                .find("nodes[0].container[0]: missing field 'name'"),
            std::string::npos);
  EXPECT_NE(error_of("nodes: [{name: rig, container: [{name: mapper, args: [--model, m]}]}]\n")
                .find("nodes[0].container[0]: unknown field 'args'"),
            std::string::npos);
  EXPECT_NE(error_of("nodes: [{name: rig, executable: rehab-mapper, container: [{name: mapper}]}]\n")
                .find("nodes[0]: unknown field 'executable'"),
            std::string::npos);
  EXPECT_NE(error_of("nodes: [{name: rig, container: [{name: mapper, parameters: {modle: {file: x}}}]}]\n")
                .find("'modle.file' is not a parameter of rehab-mapper"),
            std::string::npos);
  // A composed component is a node of the file: the same node twice would take the same commands.
  EXPECT_NE(
      error_of(
          "nodes: [{name: rig, container: [{name: mapper}]}, {executable: rehab-mapper, name: mapper}]\n")
          .find("nodes[1].name: 'mapper' is the name of an earlier node too"),
      std::string::npos);
  EXPECT_NE(error_of("nodes: [{name: rig, container: [{name: mapper}, {name: mapper}]}]\n")
                .find("nodes[0].container[1].name: 'mapper' is the name of an earlier node too"),
            std::string::npos);
}

}  // namespace
}  // namespace rehab::cli
