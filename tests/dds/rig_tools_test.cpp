// `rehab launch`, `rehab topic` and `rehab lifecycle` against the real components on loopback (label
// integration). Each test has a DDS domain id of its own (90-94, see harness.hpp); every wait is bounded
// and every child is killed if the test fails.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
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

// Alive and not a zombie: a reparented child that has exited may wait a moment for its new parent to reap it.
bool process_alive(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const auto paren = line.rfind(')');
  return paren != std::string::npos && paren + 2 < line.size() && line[paren + 2] != 'Z';
}

TEST(RehabLaunch, ChildrenDieWithTheLauncherEvenOnSigkill) {
  const fs::path dir = test_dir("orphans");
  const fs::path file = dir / "orphans.launch.yaml";
  const fs::path pid_file = dir / "sleeper.pid";
  write_file(file,
             "nodes:\n"
             "  - name: sleeper\n"
             "    executable: /bin/sh\n"
             "    args: [-c, 'echo $$ > " +
                 pid_file.string() + ".tmp && mv " + pid_file.string() + ".tmp " + pid_file.string() +
                 " && exec sleep 60']\n");
  Child launch("launch", {kBin + "/rehab", "launch", file.string()}, dir / "launch.log");
  pid_t sleeper = -1;
  const auto end = SteadyClock::now() + 20s;
  while (SteadyClock::now() < end && sleeper < 0) {
    std::ifstream in(pid_file);
    if (!(in >> sleeper)) sleeper = -1;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_GT(sleeper, 0) << launch.log();
  ASSERT_TRUE(process_alive(sleeper));
  launch.signal(SIGKILL);
  ASSERT_TRUE(launch.wait_for_exit(10s)) << launch.log();
  const auto gone_by = SteadyClock::now() + 10s;
  while (SteadyClock::now() < gone_by && process_alive(sleeper)) std::this_thread::sleep_for(20ms);
  const bool orphan_left = process_alive(sleeper);
  if (orphan_left) kill(sleeper, SIGKILL);
  EXPECT_FALSE(orphan_left) << "the launcher's child outlived it: " << launch.log();
}

TEST(RehabLaunch, ExecutableThatCannotRunIsNamed) {
  const fs::path dir = test_dir("noexec");
  const fs::path file = dir / "noexec.launch.yaml";
  // Executable by its mode bits, so the file check passes, but no kernel can run it: the exec fails.
  const fs::path bogus = dir / "not-a-program";
  write_file(bogus, std::string("\x7f"
                                "ELF garbage",
                                12));
  fs::permissions(bogus, fs::perms::owner_all);
  write_file(file, "nodes:\n  - name: bogus\n    executable: " + bogus.string() + "\n");
  Child launch("launch", {kBin + "/rehab", "launch", file.string()}, dir / "launch.log");
  const auto rc = launch.wait_for_exit(10s);
  ASSERT_TRUE(rc) << launch.log();
  EXPECT_NE(*rc, 0) << launch.log();
  EXPECT_NE(launch.log().find("cannot start bogus (" + bogus.string() + "): Exec format error"),
            std::string::npos)
      << launch.log();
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
  const int domain = 90;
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
  // Every node active first (bounded), then discovery: a loaded machine can need more than one listing.
  for (const char* node : {"mapper", "actuator_bridge", "sensor_bridge"}) {
    Child get(std::string("get_") + node,
              {kBin + "/rehab", "lifecycle", "get", node, "--domain", std::to_string(domain), "--expect",
               "state=active", "--timeout", "30"},
              dir / (std::string("get_") + node + ".log"));
    const auto get_rc = get.wait_for_exit(40s);
    ASSERT_TRUE(get_rc) << get.log();
    ASSERT_EQ(*get_rc, 0) << get.log() << launch.log();
  }
  const std::vector<std::string> expected = {"/rehab/arm/joint_states [sensor_msgs/msg/JointState]",
                                             "/rehab/leg/setpoints [sensor_msgs/msg/JointState]",
                                             "/diagnostics [diagnostic_msgs/msg/DiagnosticArray]"};
  std::string listed;
  for (int attempt = 0; attempt < 5; ++attempt) {
    Child list(
        "list",
        {kBin + "/rehab", "topic", "list", "-t", "--domain", std::to_string(domain), "--duration", "2"},
        dir / "list.log");
    const auto list_rc = list.wait_for_exit(20s);
    ASSERT_TRUE(list_rc);
    // 1: nothing seen within the spin time (discovery is slow on a loaded machine): try again.
    ASSERT_TRUE(*list_rc == 0 || *list_rc == 1) << list.log();
    listed = list.log();
    if (std::all_of(expected.begin(), expected.end(),
                    [&](const std::string& e) { return listed.find(e) != std::string::npos; }))
      break;
  }
  for (const std::string& e : expected) EXPECT_NE(listed.find(e), std::string::npos) << e << "\n" << listed;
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
  const int domain = 91;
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

// As a ROS 2 user works: ROS_DOMAIN_ID instead of --domain (for the component and the tools), ROS names,
// `topic list -t`, `topic info`, `echo --count` and `--once`, and radians on the wire (REP 103).
TEST(RehabTopic, EchoListInfoWithRosNamesRosDomainIdAndRadiansOnTheWire) {
  const int domain = 92;
  const fs::path dir = test_dir("echo");
  ASSERT_EQ(setenv("ROS_DOMAIN_ID", std::to_string(domain).c_str(), 1), 0);  // inherited by the children
  std::vector<std::string> bridge_args = sensor_bridge(domain, 1.0);
  bridge_args.erase(bridge_args.begin() + 1, bridge_args.begin() + 3);  // no --domain: ROS_DOMAIN_ID
  Child bridge("bridge", bridge_args, dir / "bridge.log");
  auto run = [&](const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), kBin + "/rehab");
    Child c(name, args, dir / (name + ".log"));
    const auto rc = c.wait_for_exit(40s);
    return std::make_pair(rc.value_or(-1), c.log());
  };
  const auto [count_rc, counted] =
      run("count", {"topic", "echo", "rt/rehab/arm/joint_states", "--count", "3", "--duration", "30"});
  const auto [once_rc, once] = run("once", {"topic", "echo", "/rehab/arm/joint_states", "--once"});
  // Discovery on a loaded machine may take longer than one spin: a few tries (exit 1: nothing seen yet).
  std::pair<int, std::string> listing;
  for (int attempt = 0; attempt < 4; ++attempt) {
    listing = run("list_" + std::to_string(attempt), {"topic", "list", "-t", "--spin-time", "3"});
    if (listing.second.find("/rehab/arm/joint_states [") != std::string::npos) break;
  }
  const auto& [list_rc, list] = listing;
  std::pair<int, std::string> information;
  for (int attempt = 0; attempt < 4; ++attempt) {
    information = run("info_" + std::to_string(attempt),
                      {"topic", "info", "rehab/arm/joint_states", "--spin-time", "3"});
    if (information.second.find("Publisher count: 1\n") != std::string::npos) break;
  }
  const auto& [info_rc, info] = information;
  ASSERT_EQ(unsetenv("ROS_DOMAIN_ID"), 0);
  bridge.signal(SIGINT);
  const auto brc = bridge.wait_for_exit(15s);
  ASSERT_TRUE(brc);
  EXPECT_EQ(*brc, 0) << bridge.log();
  EXPECT_NE(bridge.log().find("domain " + std::to_string(domain)), std::string::npos) << bridge.log();

  ASSERT_EQ(count_rc, 0) << counted;
  EXPECT_EQ(occurrences(counted, "---\n"), 3u) << counted;
  EXPECT_EQ(occurrences(counted, "- right_shoulder_flexion\n"), 3u) << counted;
  EXPECT_EQ(occurrences(counted, "- right_elbow_flexion\n"), 3u) << counted;
  EXPECT_EQ(occurrences(counted, "frame_id: seq="), 3u) << counted;
  ASSERT_EQ(once_rc, 0) << once;
  EXPECT_EQ(occurrences(once, "---\n"), 1u) << once;
  // The printed positions are the trial's degrees in radians: seq=n is sample n of the trial.
  std::smatch seq_m, pos_m;
  ASSERT_TRUE(std::regex_search(once, seq_m, std::regex("frame_id: seq=([0-9]+)"))) << once;
  ASSERT_TRUE(std::regex_search(once, pos_m, std::regex("position:\n- ([-0-9.e]+)\n- ([-0-9.e]+)"))) << once;
  const rehab::Trial trial = rehab::io::load_trial(kTrial, rehab::io::LoadOptions{});
  const std::size_t n = std::stoul(seq_m[1].str()) % trial.size();
  for (int c = 0; c < 2; ++c) {
    const double deg = trial.angles_deg[static_cast<std::size_t>(c)][n];
    EXPECT_NEAR(std::stod(pos_m[c + 1].str()), deg * M_PI / 180.0, 1e-12) << "channel " << c << "\n" << once;
  }
  ASSERT_EQ(list_rc, 0) << list;
  EXPECT_NE(list.find("/rehab/arm/joint_states [sensor_msgs/msg/JointState]\n"), std::string::npos) << list;
  EXPECT_EQ(list.find("rt/"), std::string::npos) << "ROS names, not DDS names\n" << list;
  ASSERT_EQ(info_rc, 0) << info;
  EXPECT_NE(info.find("Type: sensor_msgs/msg/JointState\n"), std::string::npos) << info;
  EXPECT_NE(info.find("Publisher count: 1\n"), std::string::npos) << info;
}

TEST(RehabTopic, UnknownTopicIsAClearError) {
  const fs::path dir = test_dir("unknown");
  Child echo("echo", {kBin + "/rehab", "topic", "echo", "rt/no/such/topic", "--domain", "93", "--wait", "1"},
             dir / "echo.log");
  const auto rc = echo.wait_for_exit(20s);
  ASSERT_TRUE(rc);
  EXPECT_EQ(*rc, 2) << echo.log();
  EXPECT_NE(echo.log().find("rehab-rig topics: /rehab/arm/joint_states"), std::string::npos) << echo.log();
  // Nobody on this domain: `topic list` says so and exits 1; a malformed ROS_DOMAIN_ID is named.
  Child list("list", {kBin + "/rehab", "topic", "list", "--domain", "93", "--spin-time", "1"},
             dir / "list.log");
  const auto lrc = list.wait_for_exit(20s);
  ASSERT_TRUE(lrc);
  EXPECT_EQ(*lrc, 1) << list.log();
  EXPECT_NE(list.log().find("no topics seen on domain 93 within 1 s"), std::string::npos) << list.log();
  ASSERT_EQ(setenv("ROS_DOMAIN_ID", "nine", 1), 0);
  Child bad("bad_env", {kBin + "/rehab", "topic", "list", "--spin-time", "0"}, dir / "bad_env.log");
  ASSERT_EQ(unsetenv("ROS_DOMAIN_ID"), 0);
  const auto brc = bad.wait_for_exit(20s);
  ASSERT_TRUE(brc);
  EXPECT_EQ(*brc, 2) << bad.log();
  EXPECT_NE(bad.log().find("environment variable ROS_DOMAIN_ID 'nine' is not a DDS domain id"),
            std::string::npos)
      << bad.log();
}

}  // namespace

namespace {

// `rehab lifecycle` against a real calibration component: a session command taken and confirmed on
// diagnostics, a node that is not there, and a shutdown to every node (domain 94).
TEST(RehabLifecycle, SessionCommandsAreConfirmedAndShutdownStopsTheNode) {
  const std::string domain = "94";
  const fs::path dir = test_dir("lifecycle");
  Child calibration(
      "calibration",
      {kBin + "/rehab-calibration", "--domain", domain, "--model", (dir / "model.yaml").string()},
      dir / "calibration.log");
  auto run = [&](const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), {kBin + "/rehab", "lifecycle"});
    args.insert(args.end(), {"--domain", domain});
    Child tool(name, std::move(args), dir / (name + ".log"));
    const auto rc = tool.wait_for_exit(60s);
    EXPECT_TRUE(rc) << name << " did not finish\n" << tool.log();
    return std::make_pair(rc.value_or(-1), tool.log());
  };

  auto [start_rc, start_log] = run(
      "start", {"set", "calibration", "session_start", "--expect", "session=collecting", "--timeout", "30"});
  EXPECT_EQ(start_rc, 0) << start_log << calibration.log();
  EXPECT_NE(start_log.find("sent session_start to 'calibration'"), std::string::npos) << start_log;
  EXPECT_NE(start_log.find("session_id: 1"), std::string::npos) << start_log;

  // An empty session fails to fit: --expect says what was reported instead, and exits 1.
  auto [stop_rc, stop_log] =
      run("stop", {"set", "calibration", "session_stop", "--expect", "sessions_fitted=1", "--timeout", "8"});
  EXPECT_EQ(stop_rc, 1) << stop_log;
  EXPECT_NE(stop_log.find("did not report sessions_fitted=1 within 8 s (last: sessions_fitted=0)"),
            std::string::npos)
      << stop_log;

  auto [get_rc, get_log] =
      run("get", {"get", "calibration", "--expect", "sessions_failed=1", "--timeout", "20"});
  EXPECT_EQ(get_rc, 0) << get_log;
  EXPECT_NE(get_log.find("calibration: active"), std::string::npos) << get_log;

  auto [absent_rc, absent_log] = run("absent", {"set", "no_such_node", "activate", "--timeout", "3"});
  EXPECT_EQ(absent_rc, 1) << absent_log;
  EXPECT_NE(absent_log.find("node 'no_such_node' not seen on domain 94 within 3 s; command not sent"),
            std::string::npos)
      << absent_log;

  auto [bad_rc, bad_log] = run("bad", {"set", "calibration", "jump"});
  EXPECT_EQ(bad_rc, 2) << bad_log;  // an input error, before anything is sent
  EXPECT_NE(bad_log.find("'jump' is not one of: configure,"), std::string::npos) << bad_log;

  auto [down_rc, down_log] = run("down", {"set", "all", "shutdown"});
  EXPECT_EQ(down_rc, 0) << down_log;
  const auto rc = calibration.wait_for_exit(20s);
  ASSERT_TRUE(rc) << calibration.log();
  EXPECT_EQ(*rc, 0) << calibration.log();
}

}  // namespace
