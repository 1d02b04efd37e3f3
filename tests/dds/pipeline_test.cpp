// The three real components on loopback: sensor bridge -> mapper -> actuator bridge, with a test participant
// that drives the sensor bridge's lifecycle over the command topic and listens to every stream.
// Checks: no arm sample lost (sequence audit on the arm stream and on the setpoints, which carry the arm
// sample's sequence number), every setpoint equal to rehab::run_online on the same trial, and no protective
// stop of the actuator during the session unless the machine explains it: a stream stop after a real-time
// probe above the rig's priority saw a CPU lose a sample period just before it (stall_probe.hpp,
// docs/RELIABILITY.md "The machine's own stalls"); such a stop is re-armed, and the re-arm must be accepted.
// A loss is never the machine's: the streams' 200-sample histories (0.5 s at x4) outlast its stalls (10-35
// ms); the probe's figures are printed with it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "harness.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab/safety/joint_limits.hpp"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "safety_watch.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "stall_probe.hpp"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;

// How the three components run: a process each, or the three in one rehab-rig process (composition).
enum class Deployment { kProcesses, kComposed };

// The whole pipeline with every participant on `profile`.
void replay_map_actuate(const std::string& profile, Deployment deployment = Deployment::kProcesses) {
  const auto t_start = SteadyClock::now();
  const int domain = 10 + static_cast<int>(getpid() % 20);  // 10-29, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_test_" + std::to_string(getpid()));
  fs::create_directories(dir);

  // The model and the reference run, computed here exactly as `rehab evaluate` does.
  std::vector<Trial> calib;
  for (int i = 1; i <= 7; ++i) calib.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
  const auto model = std::make_shared<const Model>(calibration::calibrate(calib, MethodParams{}).model);
  const fs::path model_file = dir / "model.yaml";
  io::save_model(*model, model_file.string());
  const std::string trial_file = bandai(8);
  const Trial trial = io::load_trial(trial_file, io::LoadOptions{});
  const TrialRun reference = run_online(model, model->params.mode, as_received(trial));
  const std::size_t n = trial.size();
  ASSERT_GT(n, 500u);
  ASSERT_FALSE(reference.mapped.empty());
  for (std::size_t i = 0; i < n; ++i) {  // the wire's nanosecond stamps carry this trial's times exactly
    const auto s = to_stamp(trial.time_s[i]);
    ASSERT_TRUE(s);
    ASSERT_EQ(to_seconds(*s), trial.time_s[i]) << i;
  }

  // The test's own participant, on the components' profile.
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, profile, ParticipantSettings{}, "rehab/test");
  Collector<sensor_msgs::msg::JointState> arm, setpoints, actuator;
  Collector<trajectory_msgs::msg::JointTrajectory> cycles;
  Collector<diagnostic_msgs::msg::DiagnosticArray> diagnostics;
  using JS = sensor_msgs::msg::JointState;
  using JSP = sensor_msgs::msg::JointStatePubSubType;
  // The streams' ends of stream (the replay's end, then the mapper's) are counted apart from the samples.
  std::atomic<int> arm_ends{0}, setpoint_ends{0};
  Reader<JS, JSP> arm_reader(participant, topics::kArmJointStates, [&](JS&& m) {
    if (is_end_of_stream(m))
      ++arm_ends;
    else
      arm.add(std::move(m));
  });
  Reader<JS, JSP> sp_reader(participant, topics::kLegSetpoints, [&](JS&& m) {
    if (is_end_of_stream(m))
      ++setpoint_ends;
    else
      setpoints.add(std::move(m));
  });
  SafetyWatch safety(participant);
  const StallProbe probe;
  Reader<JS, JSP> act_reader(participant, topics::kActuatorJointStates,
                             [&](JS&& m) { actuator.add(std::move(m)); });
  Reader<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType> cycle_reader(
      participant, topics::kRestoredCycle,
      [&](trajectory_msgs::msg::JointTrajectory&& m) { cycles.add(std::move(m)); });
  Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> diag_reader(
      participant, topics::kDiagnostics,
      [&](diagnostic_msgs::msg::DiagnosticArray&& m) { diagnostics.add(std::move(m)); });
  Writer<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType> command(
      participant, topics::kLifecycleCommand);

  const std::string bin = REHAB_BIN_DIR;
  const std::string dom = std::to_string(domain);
  ChildSet children(dir, 180s);
  const std::string on_profile = "dds.participant_profile=" + profile;
  if (deployment == Deployment::kProcesses) {
    children.start("mapper", {bin + "/rehab-mapper", "--domain", dom, "--model", model_file.string(),
                              "--param", on_profile});
    children.start("actuator_bridge",
                   {bin + "/rehab-actuator-bridge", "--domain", dom, "--param", on_profile});
    children.start("sensor_bridge", {bin + "/rehab-sensor-bridge", "--domain", dom, "--file", trial_file,
                                     "--speed", "4", "--param", "lifecycle.autostart=false", "--param",
                                     "replay.min_subscribers=2", "--param", on_profile});
  } else {
    // The same parameters, each for its component: one process, three nodes.
    children.start("rig", {bin + "/rehab-rig",
                           "--domain",
                           dom,
                           "--component",
                           "mapper",
                           "--component",
                           "actuator_bridge",
                           "--component",
                           "sensor_bridge",
                           "--param",
                           "mapper:model.file=" + model_file.string(),
                           "--param",
                           "mapper:" + on_profile,
                           "--param",
                           "actuator_bridge:" + on_profile,
                           "--param",
                           "sensor_bridge:replay.file=" + trial_file,
                           "--param",
                           "sensor_bridge:replay.speed=4",
                           "--param",
                           "sensor_bridge:lifecycle.autostart=false",
                           "--param",
                           "sensor_bridge:replay.min_subscribers=2",
                           "--param",
                           "sensor_bridge:" + on_profile});
  }
  auto logs = [&] { return children.logs(); };
  auto wait_until = [&](const std::function<bool()>& ready, std::chrono::milliseconds timeout,
                        const char* what) { return children.wait_until(ready, timeout, what); };
  auto send = [&](const std::string& node, std::uint8_t transition) {
    rehab_msgs::msg::LifecycleCommand c;
    c.node(node);
    c.transition(transition);
    ASSERT_TRUE(command.write(c));
  };

  ASSERT_TRUE(wait_until(
      [&] { return command.matched() >= 3 && sp_reader.matched() >= 1 && act_reader.matched() >= 1; }, 30s,
      "discovery of the three components"));
  send("sensor_bridge", rehab_msgs::msg::LifecycleCommand_Constants::CONFIGURE);
  ASSERT_TRUE(
      wait_until([&] { return arm_reader.matched() >= 1; }, 20s, "the configured sensor bridge's writer"));
  send("sensor_bridge", rehab_msgs::msg::LifecycleCommand_Constants::ACTIVATE);
  const auto replay_budget =
      std::chrono::milliseconds(static_cast<long>(trial.duration_s() / 4.0 * 1000.0)) + 30s;
  // What each side got, and each node's last diagnostics (received, lost, gaps): where a stream stopped.
  auto progress = [&] {
    std::ostringstream o;
    o << "the test got " << arm.size() << " of " << n << " arm samples, " << setpoints.size()
      << " setpoints, " << actuator.size() << " actuator states (arm lost " << arm_reader.lost()
      << ", setpoints lost " << sp_reader.lost() << "); setpoints missing:";
    std::vector<bool> got(n, false);
    for (const auto& m : setpoints.items())
      if (const auto seq = parse_seq_frame_id(m.header().frame_id()); seq && *seq < n) got[*seq] = true;
    for (std::size_t i = 0; i < n; ++i)
      if (!got[i] && (i == 0 || got[i - 1])) {
        std::size_t j = i;
        while (j + 1 < n && !got[j + 1]) ++j;
        o << " " << i << (j > i ? "-" + std::to_string(j) : "");
      }
    o << "\n";
    std::map<std::string, std::string> last;
    for (const auto& a : diagnostics.items())
      for (const auto& st : a.status()) {
        std::string line = st.message() + ":";
        for (const auto& kv : st.values()) line += " " + kv.key() + "=" + kv.value();
        last[st.name()] = line;
      }
    for (const auto& [name, line] : last) o << name << " " << line << "\n";
    return o.str();
  };
  // The stops of the session: the actuator's stops until the test has all but the last 40 setpoints (0.1 s
  // at x4: a stop that late could not be re-armed, no setpoints follow; the end is judged on its own below,
  // where the stream's end_of_stream holds the joint without a stop). Each must be the machine's; it is
  // re-armed at once (`rehab rearm`, setpoints flowing) and the re-arm must be accepted. Tracking again
  // cannot be checked here: the session (2.1 s at x4) is shorter than the bridge's 2 s ramp-in (the fault
  // tests check it, tests/dds/safety_fault_test.cpp).
  const std::uint64_t stops_before = safety.latest() ? safety.latest()->stops() : 0;
  std::uint64_t stops_seen = stops_before;
  std::size_t rearms = 0;
  const std::size_t session_end = n > 40 ? n - 40 : 0;
  const auto watch_stops = [&] {
    if (setpoints.size() >= session_end) return;
    const std::vector<Safety> stops = stops_since(safety.all(), stops_seen);
    if (stops.empty()) return;
    for (const Safety& stop : stops) {
      const auto at = stamp_wall_time(stop.header().stamp());
      std::printf(
          "[ figures  ] a stop in the session (%s: %s) after the machine stalled for %.1f ms in the 200 ms "
          "before (real-time probe: %s)\n",
          stop.cause_name().c_str(), stop.detail().c_str(),
          static_cast<double>(probe.stalled_within(at, StallProbe::kStopWindow).count()) / 1000.0,
          probe.realtime() ? "yes" : "no");
      EXPECT_TRUE(is_stream_cause(stop.cause()) && probe.explains_stop_at(at))
          << "a stop that the machine does not explain: " << stop.cause_name() << ": " << stop.detail();
      stops_seen = stop.stops();
    }
    ++rearms;
    Child rearm("rearm_" + std::to_string(rearms),
                {bin + "/rehab", "rearm", "--domain", dom, "--node", "actuator_bridge", "--timeout", "5"},
                dir / ("rearm_" + std::to_string(rearms) + ".log"));
    const auto rc = rearm.wait_for_exit(10s);
    EXPECT_EQ(rc, 0) << "the re-arm after the machine's stop\n" << rearm.log();
  };
  ASSERT_TRUE(wait_until(
      [&] {
        watch_stops();
        return setpoints.size() >= n && arm.size() >= n;
      },
      replay_budget, "one setpoint per arm sample"))
      << progress() << "the machine's longest stall: " << probe.longest().count()
      << " us (real-time probe: " << (probe.realtime() ? "yes" : "no") << ")\n";
  std::printf(
      "[ figures  ] the machine's longest stall: %.1f ms (real-time probe: %s); stops in the session: %llu\n",
      static_cast<double>(probe.longest().count()) / 1000.0, probe.realtime() ? "yes" : "no",
      static_cast<unsigned long long>(stops_seen - stops_before));
  ASSERT_TRUE(wait_until([&] { return setpoint_ends >= 1; }, 5s, "the setpoints' end of stream"))
      << progress();
  std::this_thread::sleep_for(300ms);  // anything extra would arrive now (and fail the counts below)
  EXPECT_EQ(arm_ends.load(), 1) << "the replay's end, once";
  // The session's normal end: the joint holds, with no stop (a late one only if the machine explains it).
  {
    namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;
    const std::vector<Safety> late = stops_since(safety.all(), stops_seen);
    for (const Safety& stop : late)
      EXPECT_TRUE(is_stream_cause(stop.cause()) &&
                  probe.explains_stop_at(stamp_wall_time(stop.header().stamp())))
          << "a stop at the session's end that the machine does not explain: " << stop.cause_name() << ": "
          << stop.detail();
    const auto last = safety.latest();
    ASSERT_TRUE(last.has_value());
    if (late.empty()) {
      EXPECT_EQ(last->state(), SC::HOLDING) << last->state_name() << "\n" << logs();
    }
  }
  if (deployment == Deployment::kComposed) {
    // The tools see the composed nodes as they see separate processes: each by its name.
    for (const char* node : {"mapper", "actuator_bridge", "sensor_bridge"}) {
      Child get(std::string("get_") + node,
                {bin + "/rehab", "lifecycle", "get", node, "--domain", dom, "--expect", "state=active",
                 "--timeout", "20"},
                dir / (std::string("get_") + node + ".log"));
      const auto rc = get.wait_for_exit(30s);
      ASSERT_TRUE(rc.has_value()) << get.log();
      EXPECT_EQ(*rc, 0) << node << ": " << get.log();
    }
    std::string info;
    for (int attempt = 0; attempt < 4; ++attempt) {
      Child topic(
          "topic_info_" + std::to_string(attempt),
          {bin + "/rehab", "topic", "info", "/rehab/leg/setpoints", "--domain", dom, "--spin-time", "2"},
          dir / ("topic_info_" + std::to_string(attempt) + ".log"));
      const auto rc = topic.wait_for_exit(20s);
      ASSERT_TRUE(rc.has_value()) << topic.log();
      info = topic.log();
      if (info.find("Publisher count: 1\n") != std::string::npos) break;
    }
    EXPECT_NE(info.find("Publisher count: 1\n"), std::string::npos)
        << "the mapper's writer, seen from outside\n"
        << info;
  }
  send("", rehab_msgs::msg::LifecycleCommand_Constants::SHUTDOWN);
  for (auto& c : children.all()) {
    const auto s = c->wait_for_exit(15s);
    ASSERT_TRUE(s.has_value()) << c->name() << " did not exit after SHUTDOWN\n" << logs();
    EXPECT_EQ(*s, 0) << c->name() << "\n" << logs();
  }

  // Sequence audit: every arm sample, once, in order; one setpoint per arm sample with its number and stamp.
  const auto arm_msgs = arm.items();
  const auto sp_msgs = setpoints.items();
  ASSERT_EQ(arm_msgs.size(), n);
  ASSERT_EQ(sp_msgs.size(), n);
  EXPECT_EQ(setpoint_ends.load(), 1)
      << "the arm stream's end passed on once (the mapper's shutdown adds none)";
  std::size_t exact = 0, valid = 0;
  double max_diff = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(parse_seq_frame_id(arm_msgs[i].header().frame_id()), i) << "arm sample " << i;
    ASSERT_EQ(parse_seq_frame_id(sp_msgs[i].header().frame_id()), i) << "setpoint " << i;
    ASSERT_EQ(to_seconds(sp_msgs[i].header().stamp()), trial.time_s[i]) << i;
    const LegSetpoint& ref = reference.setpoints[i];
    const auto& pos = sp_msgs[i].position();
    ASSERT_EQ(pos.size(), ref.valid ? 2u : 0u) << "setpoint " << i << " validity";
    if (!ref.valid) continue;
    ++valid;
    const double d =
        std::max(std::abs(wire_to_deg(pos[0]) - ref.hip_deg), std::abs(wire_to_deg(pos[1]) - ref.knee_deg));
    max_diff = std::max(max_diff, d);
    exact += pos[0] == deg_to_wire(ref.hip_deg) && pos[1] == deg_to_wire(ref.knee_deg);
  }
  EXPECT_GT(valid, n / 2);
  EXPECT_LE(max_diff, 1e-9);
  EXPECT_EQ(exact, valid) << "setpoints not bit-exact (max difference " << max_diff << ")";

  // One restored cycle per accepted arm cycle; the actuator followed within its limits; diagnostics from all.
  EXPECT_EQ(cycles.size(), reference.mapped.size());
  const auto act = actuator.items();
  EXPECT_GT(act.size(), 10u);
  const safety::JointLimitSet limits =
      safety::load_joint_limits(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml");
  for (const auto& s : act) {
    ASSERT_EQ(s.position().size(), 2u);
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_GE(wire_to_deg(s.position()[j]), limits[j].min_position_deg) << safety::kJointNames[j];
      EXPECT_LE(wire_to_deg(s.position()[j]), limits[j].max_position_deg) << safety::kJointNames[j];
    }
  }
  std::set<std::string> reporting;
  for (const auto& a : diagnostics.items())
    for (const auto& st : a.status()) reporting.insert(st.name());
  EXPECT_EQ(reporting,
            (std::set<std::string>{"rehab/actuator_bridge", "rehab/mapper", "rehab/sensor_bridge"}));

  const double elapsed = std::chrono::duration<double>(SteadyClock::now() - t_start).count();
  std::cout << "replayed " << n << " samples (" << trial.duration_s() << " s at x4), " << valid
            << " valid setpoints, " << exact << " bit-exact, " << cycles.size() << " cycles, " << act.size()
            << " actuator states, " << elapsed << " s\n";
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(DdsPipeline, ReplayMapActuateLosesNothingAndEqualsRunOnline) { replay_map_actuate("rehab_loopback"); }

// The same over shared memory (rehab_local): the profile for one computer's components.
TEST(DdsPipeline, SharedMemoryProfileLosesNothingAndEqualsRunOnline) { replay_map_actuate("rehab_local"); }

// The three in one rehab-rig process (docs/COMPONENTS.md "Composition"): between them Fast DDS delivers
// intra-process, to the test's participant over loopback as before; the same samples, setpoints and stops.
TEST(DdsPipeline, ComposedRigLosesNothingAndEqualsRunOnline) {
  replay_map_actuate("rehab_loopback", Deployment::kComposed);
}

}  // namespace
}  // namespace rehab::components
