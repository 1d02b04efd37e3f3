// The launch file of `rehab launch` (docs/CLI.md § rehab launch): which component processes to start, with
// which arguments. Parsing only; cmd_launch.cpp starts and watches the processes.
//
//   const LaunchFile file = parse_launch_file("tools/launch/training_session.launch.yaml", std::nullopt);
//   for (const NodeEntry& n : file.nodes) ...   // n.executable resolved, n.args ready for exec
//
// Every fault is an InputError naming the file and the field (nodes[1].executable: ...).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace rehab::cli {

struct NodeEntry {
  std::string name;
  std::string executable;  // resolved path
  std::vector<std::string> args;
};

struct LaunchFile {
  std::vector<NodeEntry> nodes;
};

// `domain_override` (--domain) wins over the file's `domain`. A bare executable name is looked up next to
// the running `rehab`.
LaunchFile parse_launch_file(const std::string& path, std::optional<int> domain_override);

// The same from the file's text; `path` names it in messages, `bin_dir` is where bare executable names are.
LaunchFile parse_launch_text(const std::string& text, const std::string& path,
                             std::optional<int> domain_override, const std::filesystem::path& bin_dir);

}  // namespace rehab::cli
