// The launch-file parser of `rehab launch` (launch_file.hpp): nodes and their arguments, faults named by
// field.
#include "launch_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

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
    for (const char* name : {"rehab-mapper", "rehab-actuator-bridge", "rehab-sensor-bridge"}) {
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
      "    parameters: {limits: {hip_deg: 30}}\n";
  const LaunchFile file = parse_launch_text(text, "x.launch.yaml", 9, bin_dir());
  ASSERT_EQ(file.nodes.size(), 2u);
  EXPECT_EQ(file.nodes[0].name, "mapper");
  EXPECT_EQ(file.nodes[0].executable, (bin_dir() / "rehab-mapper").string());
  EXPECT_EQ(file.nodes[0].args, (std::vector<std::string>{"--domain", "9", "--model", "out/model.yaml"}));
  EXPECT_EQ(file.nodes[1].name, "rehab-actuator-bridge");
  EXPECT_EQ(file.nodes[1].args, (std::vector<std::string>{"--domain", "9", "--param", "limits.hip_deg=30"}));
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

}  // namespace
}  // namespace rehab::cli
