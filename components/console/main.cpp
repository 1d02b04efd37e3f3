// rehab-console: the component in a process of its own (console_component.cpp); rehab-rig runs it beside
// others in one process.
#include "console_component.hpp"

int main(int argc, char** argv) {
  const rehab::components::ComponentEntry entry = rehab::components::console_component();
  return rehab::components::run_node(argc, argv, entry.spec, entry.factory);
}
