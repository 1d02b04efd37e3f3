// The rig of the console's multi-process tests (tests/dds/harness.hpp: children, logs, watchdog): the
// actuator bridge, a mapper with a model calibrated here, the sensor bridge replaying a bundled walk, and
// rehab-console on a free port of 127.0.0.1; the test's own participant records what the rig published.
//
//   ConsoleRig rig(75, "protocol");
//   rig.actuator();  rig.mapper(rig.model());
//   const int port = rig.console();               // parsed from "rehab-console: listening on ..."
//   rig.sensor(/*readers=*/4);                     // mapper, console, this test and the gate
//   rig.release_sensor();                          // the gate, once the console matched the arm writer
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "diagnostics.hpp"
#include "harness.hpp"
#include "model_fixture.hpp"
#include "rehab/components/dds.hpp"
#include "safety_watch.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "stall_probe.hpp"

namespace rehab::console::test {

using namespace rehab::components;
using namespace rehab::components::dds_test;
using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;

inline const std::string kBin = REHAB_BIN_DIR;
inline const std::string kToken = "7f3a9c0e5b2d4f6a8c1e3b5d7f9a0c2e";

// The seq=<n> of each sample, in arrival order; the gaps and repeats of that run.
inline std::vector<std::uint64_t> seqs_of(const std::vector<JS>& ms) {
  std::vector<std::uint64_t> out;
  for (const JS& m : ms) out.push_back(parse_seq_frame_id(m.header().frame_id()).value_or(~0ull));
  return out;
}
inline std::string seq_problems(const std::vector<std::uint64_t>& seqs) {
  std::string why;
  for (std::size_t i = 1; i < seqs.size() && why.size() < 400; ++i)
    if (seqs[i] != seqs[i - 1] + 1) why += " " + std::to_string(seqs[i - 1]) + "->" + std::to_string(seqs[i]);
  return why;
}

class ConsoleRig {
 public:
  ConsoleRig(int domain, const std::string& name, std::chrono::seconds limit = std::chrono::seconds(150))
      : domain_(domain),
        dir_(fs::temp_directory_path() / ("rehab_console_" + name + "_" + std::to_string(getpid()))),
        children_((fs::create_directories(dir_), dir_), limit) {
    load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
    participant_ =
        std::make_unique<Participant>(domain_, "rehab_loopback", ParticipantSettings{}, "rehab/console_test");
    safety_ = std::make_unique<SafetyWatch>(*participant_);
    arm_reader_ = std::make_unique<Reader<JS, JSP>>(*participant_, topics::kArmJointStates,
                                                    [this](JS&& m) { arm_.add(std::move(m)); });
    setpoint_reader_ = std::make_unique<Reader<JS, JSP>>(*participant_, topics::kLegSetpoints,
                                                         [this](JS&& m) { setpoints_.add(std::move(m)); });
    diag_reader_ = std::make_unique<
        Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType>>(
        *participant_, topics::kDiagnostics,
        [this](diagnostic_msgs::msg::DiagnosticArray&& m) { diagnostics_.add(std::move(m)); });
  }
  ~ConsoleRig() {
    gate_.reset();
    arm_reader_.reset();
    setpoint_reader_.reset();
    diag_reader_.reset();
    safety_.reset();
    participant_.reset();
    if (!::testing::Test::HasFailure()) {
      std::error_code ec;
      fs::remove_all(dir_, ec);
    }
  }

  std::string dom() const { return std::to_string(domain_); }
  const fs::path& dir() const { return dir_; }
  ChildSet& children() { return children_; }

  fs::path model() { return seven_walk_model(dir_ / "model.yaml"); }
  Child& actuator() {
    return children_.start("actuator_bridge",
                           realtime({kBin + "/rehab-actuator-bridge", "--domain", dom(), "--param",
                                     "soft_start.ramp_in_s=0.5", "--param", "sim.initial.knee_deg=5"}));
  }
  Child& mapper(const fs::path& model) {
    return children_.start("mapper",
                           realtime({kBin + "/rehab-mapper", "--domain", dom(), "--model", model.string()}));
  }
  // The walk replayed in a loop, with the leg; it starts once `arm_readers` subscribers matched.
  Child& sensor(int arm_readers) {
    return children_.start("sensor_bridge",
                           realtime({kBin + "/rehab-sensor-bridge", "--domain", dom(), "--file", bandai(8),
                                     "--loop", "--param", "replay.publish_leg=true", "--param",
                                     "replay.min_subscribers=" + std::to_string(arm_readers), "--param",
                                     "replay.min_leg_subscribers=1"}));
  }
  // Once the console and this test have matched the sensor bridge's arm writer (discovery is not symmetric:
  // the writer may count a reader that has not matched it yet, which would miss the first samples), the
  // last of the `arm_readers` the sensor bridge waits for: it starts. A failure when that does not happen.
  void release_sensor() {
    children_.wait_until(
        [&] {
          return diagnostics_of("console")["writers:/rehab/arm/joint_states"] == "1" &&
                 arm_reader_->matched() > 0;
        },
        std::chrono::seconds(20), "the console and the test matching the arm writer");
    gate_ = std::make_unique<Reader<JS, JSP>>(*participant_, topics::kArmJointStates, [](JS&&) {});
  }
  // Waits until the actuator has tracked for `periods` control periods in a row. A stop before that (a
  // setpoint late by a few ms beyond the 30 ms deadline on a loaded machine: the bridge's correct reaction,
  // not the console's doing) is re-armed with `rehab rearm` (printed), at most twice.
  bool wait_tracking(std::size_t periods) {
    namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;
    for (int attempt = 0;; ++attempt) {
      const bool ok = children_.wait_until(
          [&] {
            const auto l = safety_->latest();
            return safety_->tracked_for(periods) || (l && l->state() == SC::STOPPED && attempt < 2);
          },
          std::chrono::seconds(60), "tracking");
      if (!ok) return false;
      if (safety_->tracked_for(periods)) return true;
      std::printf("[ figures  ] a stop (%s: %s), re-armed\n", safety_->latest()->cause_name().c_str(),
                  safety_->latest()->detail().c_str());
      Child c("rearm_" + std::to_string(attempt), {kBin + "/rehab", "rearm", "--domain", dom()},
              dir_ / ("rearm_" + std::to_string(attempt) + ".log"));
      (void)c.wait_for_exit(std::chrono::seconds(30));
    }
  }
  // rehab-console on a free port; its port, once it said it listens (0 on failure, with a test failure).
  int console(const std::string& name = "console", std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {
        kBin + "/rehab-console", "--domain", dom(), "--port", "0", "--token", kToken, "--web-root",
        web_root().string()};
    args.insert(args.end(), extra.begin(), extra.end());
    Child& c = children_.start(name, args);
    console_ = &c;
    int port = 0;
    const std::regex line("rehab-console: listening on http://127\\.0\\.0\\.1:([0-9]+)/");
    children_.wait_until(
        [&] {
          std::smatch m;
          const std::string log = c.log();
          if (!std::regex_search(log, m, line)) return false;
          port = std::stoi(m[1]);
          return true;
        },
        std::chrono::seconds(20), "the console's listening line");
    return port;
  }
  Child* console_child() { return console_; }

  // A web root of the test's own (the page's files are the page helper's): one index.html.
  fs::path web_root() {
    const fs::path root = dir_ / "web";
    if (!fs::exists(root / "index.html")) {
      fs::create_directories(root);
      std::ofstream(root / "index.html") << "<!doctype html><title>console test</title>\n";
    }
    return root;
  }

  std::vector<JS> arm() { return arm_.items(); }
  std::vector<JS> setpoints() { return setpoints_.items(); }
  std::size_t arm_count() { return arm_.size(); }
  std::size_t setpoint_count() { return setpoints_.size(); }
  SafetyWatch& safety() { return *safety_; }
  std::map<std::string, std::string> diagnostics_of(const std::string& node) {
    return latest(diagnostics_, node);
  }

 private:
  int domain_;
  fs::path dir_;
  ChildSet children_;
  Child* console_ = nullptr;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<SafetyWatch> safety_;
  Collector<JS> arm_, setpoints_;
  Collector<diagnostic_msgs::msg::DiagnosticArray> diagnostics_;
  std::unique_ptr<Reader<JS, JSP>> arm_reader_, setpoint_reader_, gate_;
  std::unique_ptr<
      Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType>>
      diag_reader_;
};

// The actuator tracked for the last `periods` periods without a stop after `stops_before`; or each such stop
// was the deadline's reaction to the machine not running even a thread above the rig's priority for a sample
// period (10 ms in all on one CPU in the 200 ms before the stop: StallProbe), and the rig tracks again once
// re-armed.
inline void expect_tracked_all_along(ConsoleRig& rig, const StallProbe& probe, std::uint64_t stops_before,
                                     std::size_t periods) {
  const std::vector<Safety> stops = stops_since(rig.safety().all(), stops_before);
  std::printf(
      "[ figures  ] the machine's longest stall: %.1f ms (real-time probe: %s); stops in the test: %zu\n",
      static_cast<double>(probe.longest().count()) / 1000.0, probe.realtime() ? "yes" : "no", stops.size());
  if (stops.empty()) {
    EXPECT_TRUE(rig.safety().tracked_for(periods))
        << "the actuator tracked all along: " << rig.safety().latest()->detail();
    return;
  }
  for (const Safety& stop : stops) {
    const auto at = stamp_wall_time(stop.header().stamp());
    const auto stall = probe.stalled_within(at, StallProbe::kStopWindow);
    std::printf("[ figures  ] a stop (%s: %s) after the machine stalled for %.1f ms in the 200 ms before\n",
                stop.cause_name().c_str(), stop.detail().c_str(),
                static_cast<double>(stall.count()) / 1000.0);
    EXPECT_TRUE(is_stream_cause(stop.cause()) && probe.explains_stop_at(at))
        << "a stop that the machine does not explain: " << stop.cause_name() << ": " << stop.detail()
        << "; the real-time probe of the CPU stalled most lost " << stall.count()
        << " us in the 200 ms before it\n"
        << rig.children().logs();
  }
  EXPECT_TRUE(rig.wait_tracking(100)) << "tracking again once re-armed";
}

}  // namespace rehab::console::test
