// rehab-rig: any set of the rig's components in one process (docs/COMPONENTS.md "Composition").
//
//   rehab-rig --component sensor_bridge --component mapper --component actuator_bridge
//       --param mapper:model.file=out/model.yaml --param sensor_bridge:replay.file=walk.bvh
//
// Each component is the same library object its own process runs (<name>_component.hpp) on a Node of its
// own: its own DDS participant ("rehab/<name>"), lifecycle command reader, diagnostics, parameters (its
// params file, default components/config/<name>.params.yaml, or --params-file NAME=FILE; --param
// NAME:PARAM=VALUE) and node loop thread, so `rehab lifecycle`, `rehab topic`, bags and the console see
// the same nodes as with one process each. Between them, Fast DDS delivers intra-process (its default,
// INTRAPROCESS_FULL: a writer hands the sample to a reader of the same process in its write call, no
// transport), and a sample taken on a listener runs at once when the node's loop is idle
// (Node::run_or_post), so a sample goes sensor bridge -> mapper -> actuator bridge on one thread, without
// a wake-up per hop. DDS stays for everyone outside the process.
//
// The process takes SIGINT/SIGTERM once and asks every node to shut down (a second signal exits at once).
// A node that ends with an error (autostart failed: 2 bad input, 3 otherwise; a fault on its loop: 3)
// shuts the others down and the process exits with its code: a composed rig is one process, up or down,
// as the launch file expects of a process. A node finalized by a lifecycle shutdown command ends alone;
// the process exits 0 when the last one has.
#include <CLI/CLI.hpp>
#include <iostream>
#include <vector>

#include "actuator_bridge_component.hpp"
#include "calibration_component.hpp"
#include "console_component.hpp"
#include "mapper_component.hpp"
#include "node_set.hpp"
#include "rehab/cli/usage.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/node.hpp"
#include "rehab/core/error.hpp"
#include "rehab/version.hpp"
#include "rig_plan.hpp"
#include "sensor_bridge_component.hpp"

namespace rehab::components {
namespace {

const std::vector<ComponentEntry>& known_components() {
  static const std::vector<ComponentEntry> entries = {sensor_bridge_component(), mapper_component(),
                                                      actuator_bridge_component(), calibration_component(),
                                                      console_component()};
  return entries;
}

const ComponentEntry& entry_of(const std::string& name) {
  for (const ComponentEntry& e : known_components())
    if (e.spec.name == name) return e;
  throw InputError("no component '" + name + "'");  // plan_rig checked it: not reached
}

int run_rig(const RigOptions& options, const std::string& qos_file) {
  std::vector<std::string> names;
  for (const ComponentEntry& e : known_components()) names.push_back(e.spec.name);
  std::vector<NodeToStart> nodes;
  for (PlannedNode& p : plan_rig(options, names, REHAB_COMPONENTS_CONFIG_DIR))
    nodes.push_back({p.name, entry_of(p.name), std::move(p.command_line), ""});
  return run_node_set("rehab-rig", nodes, OnNodeFailure::kShutDownAll, qos_file);
}

}  // namespace
}  // namespace rehab::components

int main(int argc, char** argv) {
  using namespace rehab::components;
  CLI::App app(
      "rehab-rig: any set of the rig's components (sensor_bridge, mapper, actuator_bridge, "
      "calibration, console) in one process, each its own node",
      "rehab-rig");
  RigOptions options;
  std::string qos_file = std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml";
  app.add_option("--component", options.components, "a component to run, in start order (repeatable)")
      ->required();
  app.add_option("--params-file", options.params_files,
                 "COMPONENT=FILE: the component's ROS 2-style params file (default "
                 "components/config/COMPONENT.params.yaml)");
  app.add_option("--param", options.params, "COMPONENT:NAME=VALUE: override a parameter (repeatable)");
  app.add_option("--domain", options.domain,
                 "DDS domain id of every node, 0-232 (default: ROS_DOMAIN_ID if set, else each one's "
                 "parameter dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--qos-profiles", qos_file, "Fast DDS XML profiles file")->capture_default_str();
  app.add_option("--secure", options.secure_dir,
                 "DDS-Security with the rig's keys in DIR, each node as its own identity");
  rehab::cli::add_version_flags(app, rehab::kSoftwareVersion);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rehab::cli::exit_on_parse_error(app, e, std::vector<std::string>(argv + 1, argv + argc));
  }
  return exit_code_of("rehab-rig", [&] { return run_rig(options, qos_file); });
}
