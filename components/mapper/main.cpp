// rehab-mapper: the component in a process of its own (mapper_component.cpp); rehab-rig runs it beside
// others in one process.
#include "mapper_component.hpp"

int main(int argc, char** argv) {
  const rehab::components::ComponentEntry entry = rehab::components::mapper_component();
  return rehab::components::run_node(argc, argv, entry.spec, entry.factory);
}
