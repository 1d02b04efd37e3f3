// The plan of a one-process rig (rehab-rig, docs/COMPONENTS.md "Composition"), pure: which components, in
// which order, each with its own command line as its own process would have it (params file, --param
// overrides), from rehab-rig's options. No DDS, no files read: unit-tested (rig_plan_test.cpp).
//
//   RigOptions o;
//   o.components = {"sensor_bridge", "mapper", "actuator_bridge"};        // --component, in start order
//   o.params_files = {"mapper=out/mapper.params.yaml"};                   // --params-file COMPONENT=FILE
//   o.params = {"mapper:model.file=out/model.yaml"};                      // --param COMPONENT:NAME=VALUE
//   const std::vector<PlannedNode> plan = plan_rig(o, {"sensor_bridge", "mapper", ...}, "components/config");
//   // plan[1].name == "mapper", plan[1].command_line.params_file == "out/mapper.params.yaml",
//   // plan[1].command_line.overrides == {"model.file=out/model.yaml"}
//
// Every mistake is an InputError naming the option and what is wrong: an unknown component (the known ones
// listed), one named twice (two nodes of one name would answer the same lifecycle commands), a
// --params-file or --param for a component not in the set, or without its COMPONENT prefix.
#pragma once

#include <string>
#include <vector>

#include "rehab/components/node.hpp"

namespace rehab::components {

struct RigOptions {
  std::vector<std::string> components;    // --component NAME, repeatable, in start order
  std::vector<std::string> params_files;  // --params-file COMPONENT=FILE
  std::vector<std::string> params;        // --param COMPONENT:NAME=VALUE
  int domain = -1;                        // --domain (every node); -1: not given
  std::string secure_dir;                 // --secure DIR (every node, each as its own identity)
};

struct PlannedNode {
  std::string name;  // the component's node name (sensor_bridge, mapper, ...)
  NodeCommandLine command_line;
};

// `known`: the node names rehab-rig can build; `config_dir`: where each one's default params file is
// (<name>.params.yaml), as its own process takes it.
std::vector<PlannedNode> plan_rig(const RigOptions& options, const std::vector<std::string>& known,
                                  const std::string& config_dir);

}  // namespace rehab::components
