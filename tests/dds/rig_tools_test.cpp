// `rehab launch` and `rehab topic` against the real components on loopback (label integration). Each test has
// a DDS domain id of its own (221-225, see harness.hpp); every wait is bounded and every
// child is killed if the test fails.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "harness.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"

namespace {

using rehab::components::dds_test::Child;

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using SteadyClock = std::chrono::steady_clock;

const std::string kBin = REHAB_BIN_DIR;
const std::string kTrial = std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_008.bvh";

fs::path test_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rehab_rig_tools_" + name + "_" + std::to_string(getpid()));
  fs::create_directories(d);
  return d;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

std::vector<std::string> sensor_bridge(int domain, double speed) {
  return {kBin + "/rehab-sensor-bridge", "--domain", std::to_string(domain), "--file", kTrial, "--speed",
          std::to_string(speed),         "--loop"};
}

TEST(RehabLaunch, ChildFailingStopsTheOthersAndIsNamed) {
  const fs::path dir = test_dir("fail");
  const fs::path file = dir / "fail.launch.yaml";
  write_file(file,
             "nodes:\n"
             "  - name: sleeper\n"
             "    executable: /bin/sh\n"
             "    args: [-c, 'sleep 60']\n"
             "  - name: failer\n"
             "    executable: /bin/sh\n"
             "    args: [-c, 'echo hello; sleep 0.5; exit 3']\n");
  Child launch("launch", {kBin + "/rehab", "launch", file.string(), "--grace", "5"}, dir / "launch.log");
  const auto rc = launch.wait_for_exit(20s);
  ASSERT_TRUE(rc) << launch.log();
  EXPECT_EQ(*rc, 1) << launch.log();
  const std::string log = launch.log();
  EXPECT_NE(log.find("[failer] hello"), std::string::npos) << log;
  EXPECT_NE(log.find("rehab launch: failer exited with status 3"), std::string::npos) << log;
  EXPECT_NE(log.find("sleeper was killed by signal"), std::string::npos) << log;
}

TEST(RehabLaunch, BadFileNamesTheField) {
  const fs::path dir = test_dir("bad");
  const fs::path file = dir / "bad.launch.yaml";
  write_file(file, "nodes:\n  - name: x\n    exe: /bin/true\n");
  Child launch("launch", {kBin + "/rehab", "launch", file.string()}, dir / "launch.log");
  const auto rc = launch.wait_for_exit(10s);
  ASSERT_TRUE(rc);
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(launch.log().find("nodes[0]: unknown field 'exe'"), std::string::npos) << launch.log();
}

TEST(RehabLaunch, ThreeComponentsStopCleanlyOnSigint) {
  const int domain = 222;
  const fs::path dir = test_dir("three");
  std::vector<rehab::Trial> calib;
  for (int i = 1; i <= 7; ++i)
    calib.push_back(rehab::io::load_trial(
        std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_00" + std::to_string(i) + ".bvh",
        rehab::io::LoadOptions{}));
  const fs::path model = dir / "model.yaml";
  rehab::io::save_model(rehab::calibration::calibrate(calib, rehab::MethodParams{}).model, model.string());
  const fs::path file = dir / "session.launch.yaml";
  write_file(file, "domain: " + std::to_string(domain) +
                       "\n"
                       "nodes:\n"
                       "  - name: mapper\n"
                       "    executable: rehab-mapper\n"
                       "    args: [--model, '" +
                       model.string() +
                       "']\n"
                       "  - name: actuator_bridge\n"
                       "    executable: rehab-actuator-bridge\n"
                       "  - name: sensor_bridge\n"
                       "    executable: rehab-sensor-bridge\n"
                       "    parameters:\n"
                       "      replay: {file: '" +
                       kTrial + "', speed: 20, loop: true}\n");
  Child launch("launch", {kBin + "/rehab", "launch", file.string(), "--grace", "10"}, dir / "launch.log");
  std::this_thread::sleep_for(2s);
  ASSERT_FALSE(launch.wait_for_exit(0ms)) << launch.log();
  Child list("list",
             {kBin + "/rehab", "topic", "list", "--domain", std::to_string(domain), "--duration", "2"},
             dir / "list.log");
  const auto list_rc = list.wait_for_exit(20s);
  ASSERT_TRUE(list_rc);
  EXPECT_EQ(*list_rc, 0) << list.log();
  EXPECT_NE(list.log().find("rt/rehab/arm/joint_states [sensor_msgs/msg/JointState]"), std::string::npos)
      << list.log();
  EXPECT_NE(list.log().find("rt/rehab/leg/setpoints [sensor_msgs/msg/JointState]"), std::string::npos)
      << list.log();
  EXPECT_NE(list.log().find("rt/diagnostics [diagnostic_msgs/msg/DiagnosticArray]"), std::string::npos)
      << list.log();
  ASSERT_FALSE(launch.wait_for_exit(0ms)) << launch.log();
  launch.signal(SIGINT);
  const auto rc = launch.wait_for_exit(30s);
  ASSERT_TRUE(rc) << launch.log();
  EXPECT_EQ(*rc, 0) << launch.log();
  const std::string log = launch.log();
  for (const char* node : {"mapper", "actuator_bridge", "sensor_bridge"}) {
    EXPECT_NE(log.find(std::string("[launch] ") + node + " exited with status 0"), std::string::npos) << log;
    EXPECT_NE(log.find(std::string("[") + node + "] "), std::string::npos) << log;
  }
}

TEST(RehabTopic, HzOfTheArmStreamIsSpeedTimes100) {
  const int domain = 223;
  const fs::path dir = test_dir("hz");
  Child bridge("bridge", sensor_bridge(domain, 2.0), dir / "bridge.log");
  Child hz("hz",
           {kBin + "/rehab", "topic", "hz", "rt/rehab/arm/joint_states", "--domain", std::to_string(domain),
            "--duration", "5"},
           dir / "hz.log");
  const auto rc = hz.wait_for_exit(30s);
  ASSERT_TRUE(rc);
  EXPECT_EQ(*rc, 0) << hz.log();
  const std::string log = hz.log();
  const std::regex rate_re("average rate: ([0-9.]+)");
  double last = -1;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), rate_re); it != std::sregex_iterator(); ++it)
    last = std::stod((*it)[1].str());
  EXPECT_NEAR(last, 200.0, 20.0) << log;
  EXPECT_NE(log.find("std dev:"), std::string::npos) << log;
  bridge.signal(SIGINT);
  const auto brc = bridge.wait_for_exit(15s);
  ASSERT_TRUE(brc);
  EXPECT_EQ(*brc, 0) << bridge.log();
}

TEST(RehabTopic, EchoCountPrintsThatManyJointStates) {
  const int domain = 224;
  const fs::path dir = test_dir("echo");
  Child bridge("bridge", sensor_bridge(domain, 1.0), dir / "bridge.log");
  Child echo("echo",
             {kBin + "/rehab", "topic", "echo", "rt/rehab/arm/joint_states", "--domain",
              std::to_string(domain), "--count", "3", "--duration", "30"},
             dir / "echo.log");
  const auto rc = echo.wait_for_exit(40s);
  ASSERT_TRUE(rc);
  EXPECT_EQ(*rc, 0) << echo.log();
  const std::string log = echo.log();
  EXPECT_EQ(occurrences(log, "---\n"), 3u) << log;
  EXPECT_EQ(occurrences(log, "- right_shoulder_flexion\n"), 3u) << log;
  EXPECT_EQ(occurrences(log, "- right_elbow_flexion\n"), 3u) << log;
  EXPECT_EQ(occurrences(log, "frame_id: seq="), 3u) << log;
  bridge.signal(SIGINT);
  const auto brc = bridge.wait_for_exit(15s);
  ASSERT_TRUE(brc);
  EXPECT_EQ(*brc, 0) << bridge.log();
}

TEST(RehabTopic, UnknownTopicIsAClearError) {
  const fs::path dir = test_dir("unknown");
  Child echo("echo", {kBin + "/rehab", "topic", "echo", "rt/no/such/topic", "--domain", "225", "--wait", "1"},
             dir / "echo.log");
  const auto rc = echo.wait_for_exit(20s);
  ASSERT_TRUE(rc);
  EXPECT_EQ(*rc, 2) << echo.log();
  EXPECT_NE(echo.log().find("rehab-rig topics: rt/rehab/arm/joint_states"), std::string::npos) << echo.log();
}

}  // namespace
