// rehab-sensor-bridge as a library object (docs/COMPONENTS.md "Composition"): its node spec (name, summary,
// command-line shortcuts) and the factory that builds it on a Node, for its own process (main.cpp) and for
// the one-process rig (rehab-rig, components/rig/).
//
//   const rehab::components::ComponentEntry e = rehab::components::sensor_bridge_component();
//   return rehab::components::run_node(argc, argv, e.spec, e.factory);   // rehab-sensor-bridge's main()
#pragma once

#include "rehab/components/node.hpp"

namespace rehab::components {

ComponentEntry sensor_bridge_component();

}  // namespace rehab::components
