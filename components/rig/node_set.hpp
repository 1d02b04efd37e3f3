// Several nodes in one process, each on its own thread (docs/COMPONENTS.md "Composition", "A clinic
// server"): what rehab-rig runs (the rig's components, one of each) and rehab-clinic runs (one mapper per
// patient, each on its patient's domain).
//
//   std::vector<NodeToStart> nodes;
//   nodes.push_back({"patient bed-1", mapper_component(), command_line, "rehab-clinic: patient bed-1"});
//   return run_node_set("rehab-clinic", nodes, OnNodeFailure::kOthersRunOn,
//   "components/config/qos_profiles.xml");
//
// Every node is built before any runs (its params, its participant, its component): a mistake in any is an
// InputError (or DdsError) prefixed by that node's label, and nothing runs. Then each node runs on a thread
// of its own until it is finalized. SIGINT/SIGTERM are taken once by the calling thread and ask every node
// to shut down (a second signal exits at once). A node that ends with an error code (2 bad input at
// configure or activate, 3 a fault) shuts the others down (kShutDownAll: a composed rig is one process, up
// or down) or leaves them running (kOthersRunOn: one patient's failure is not another's). A node that has
// ended is destroyed at once (its participant leaves the domain, as a process that exits). Returns when the
// last node has ended: 0, or the first failing node's code.
#pragma once

#include <string>
#include <vector>

#include "rehab/components/node.hpp"

namespace rehab::components {

struct NodeToStart {
  std::string label;  // how messages name the node: "mapper" (rehab-rig), "patient bed-1" (rehab-clinic)
  ComponentEntry entry;
  NodeCommandLine command_line;
  std::string log_name;  // what the node's lines on stderr begin with; empty: its program's name
};

enum class OnNodeFailure { kShutDownAll, kOthersRunOn };

// `qos_file`: the Fast DDS XML profiles file every node's participant takes its profile from.
int run_node_set(const std::string& program, const std::vector<NodeToStart>& nodes, OnNodeFailure on_failure,
                 const std::string& qos_file);

}  // namespace rehab::components
