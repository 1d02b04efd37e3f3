// rehab-actuator-bridge: the component in a process of its own (actuator_bridge_component.cpp); rehab-rig
// runs it beside others in one process.
#include "actuator_bridge_component.hpp"

int main(int argc, char** argv) {
  const rehab::components::ComponentEntry entry = rehab::components::actuator_bridge_component();
  return rehab::components::run_node(argc, argv, entry.spec, entry.factory);
}
