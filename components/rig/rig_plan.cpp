#include "rig_plan.hpp"

#include <algorithm>

#include "rehab/core/error.hpp"

namespace rehab::components {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// The component a prefixed value is for ("mapper=FILE", "mapper:NAME=VALUE"): the index in `plan`, or an
// InputError naming the option, the value and what is wrong.
std::size_t owner(const std::string& option, const std::string& value, char separator,
                  const std::vector<PlannedNode>& plan, std::string& rest) {
  const std::size_t at = value.find(separator);
  const std::string form = option == "--params-file" ? "COMPONENT=FILE" : "COMPONENT:NAME=VALUE";
  if (at == std::string::npos || at == 0)
    throw InputError(option + " '" + value + "': must be " + form + " (which component it is for)");
  const std::string name = value.substr(0, at);
  rest = value.substr(at + 1);
  for (std::size_t i = 0; i < plan.size(); ++i)
    if (plan[i].name == name) return i;
  std::vector<std::string> names;
  for (const PlannedNode& n : plan) names.push_back(n.name);
  throw InputError(option + " '" + value + "': component '" + name +
                   "' is not in this rig (--component: " + joined(names) + ")");
}

}  // namespace

std::vector<PlannedNode> plan_rig(const RigOptions& options, const std::vector<std::string>& known,
                                  const std::string& config_dir) {
  require(!options.components.empty(),
          "no component to run: name each with --component NAME (one of " + joined(known) + ")");
  std::vector<PlannedNode> plan;
  for (const std::string& name : options.components) {
    require(std::find(known.begin(), known.end(), name) != known.end(),
            "--component '" + name + "': no such component (one of " + joined(known) + ")");
    require(std::none_of(plan.begin(), plan.end(), [&](const PlannedNode& n) { return n.name == name; }),
            "--component '" + name +
                "' is given twice: one process runs each component once (two nodes of one name would "
                "take the same lifecycle commands)");
    PlannedNode n;
    n.name = name;
    n.command_line.params_file = config_dir + "/" + name + ".params.yaml";
    n.command_line.domain = options.domain;
    n.command_line.secure_dir = options.secure_dir;
    plan.push_back(std::move(n));
  }
  std::vector<bool> file_given(plan.size(), false);
  for (const std::string& v : options.params_files) {
    std::string file;
    const std::size_t i = owner("--params-file", v, '=', plan, file);
    require(!file.empty(), "--params-file '" + v + "': the file name is empty");
    require(!file_given[i], "--params-file '" + v + "': a second params file for '" + plan[i].name +
                                "' (one file per component; override single names with --param)");
    file_given[i] = true;
    plan[i].command_line.params_file = file;
  }
  for (const std::string& v : options.params) {
    std::string assignment;
    const std::size_t i = owner("--param", v, ':', plan, assignment);
    const std::size_t eq = assignment.find('=');
    require(
        eq != std::string::npos && eq > 0,
        "--param '" + v + "': must be COMPONENT:NAME=VALUE (no NAME=VALUE after '" + plan[i].name + ":')");
    plan[i].command_line.overrides.push_back(assignment);
  }
  return plan;
}

}  // namespace rehab::components
