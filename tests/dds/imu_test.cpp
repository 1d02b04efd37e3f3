// Wearable IMUs into the rig with the real programs on loopback (docs/IMU.md), domains 85-89:
//   (1) the offline chain, `rehab imu synth` of a bundled BVH walk into a bag, `rehab imu calibrate` on it,
//       `rehab imu angles` into a CSV; then live, rehab-sensor-bridge with source.kind imu (the leg too:
//       replay.publish_leg) fed by `rehab play` of the same bag: every joint state published equals the
//       offline CSV's angle at its stamp bit for bit (both run OnlineImuAngles on the same samples), from
//       the N-pose's end to the bag's end, and no sample set is dropped;
//   (2) the calibration the bridge is given: missing, malformed (a field), of the other side, or stale,
//       each refused at configure with exit 2 and a message naming the file and the field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/io/formats.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;
using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;
using Diag = diagnostic_msgs::msg::DiagnosticArray;
using DiagP = diagnostic_msgs::msg::DiagnosticArrayPubSubType;

const std::string kRehab = std::string(REHAB_BIN_DIR) + "/rehab";
const std::string kBridge = std::string(REHAB_BIN_DIR) + "/rehab-sensor-bridge";

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs a CLI step to its end (bounded): its exit status, its log in `dir`.
int run_step(ChildSet& children, const std::string& name, std::vector<std::string> args) {
  Child& c = children.start(name, std::move(args));
  const std::optional<int> status = c.wait_for_exit(std::chrono::milliseconds(120000));
  return status.value_or(-1);
}

struct Offline {
  fs::path dir, bag, calibration, csv;
};

// The offline chain once per test process: synth -> calibrate -> angles.
const Offline& offline() {
  static const Offline o = [] {
    Offline r;
    r.dir = fs::temp_directory_path() / ("rehab_dds_imu_" + std::to_string(getpid()));
    fs::remove_all(r.dir);
    fs::create_directories(r.dir);
    r.bag = r.dir / "imu_bag";
    r.calibration = r.dir / "imu_cal.yaml";
    r.csv = r.dir / "angles.csv";
    ChildSet children(r.dir, 300s);
    EXPECT_EQ(run_step(children, "synth", {kRehab, "imu", "synth", bandai(3), "-o", r.bag.string()}), 0)
        << read_text(r.dir / "synth.log");
    EXPECT_EQ(run_step(children, "calibrate",
                       {kRehab, "imu", "calibrate", r.bag.string(), "-o", r.calibration.string()}),
              0)
        << read_text(r.dir / "calibrate.log");
    EXPECT_EQ(run_step(children, "angles",
                       {kRehab, "imu", "angles", r.bag.string(), "--calibration", r.calibration.string(),
                        "-o", r.csv.string()}),
              0)
        << read_text(r.dir / "angles.log");
    return r;
  }();
  return o;
}

TEST(DdsImu, TheBridgesLiveAnglesFromAPlayedImuBagEqualRehabImuAnglesBitForBit) {
  const int domain = 85 + static_cast<int>(getpid() % 5);  // 85-89, see harness.hpp
  const Offline& o = offline();
  ASSERT_TRUE(fs::exists(o.csv));
  io::LoadOptions keep;
  keep.rate_hz = 0.0;
  const Trial want = io::read_canonical_csv(o.csv.string(), keep);
  ASSERT_GT(want.size(), 1000u);

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  Collector<JS> arm, leg;
  Collector<Diag> diagnostics;
  Reader<JS, JSP> arm_reader(participant, topics::kArmJointStates, [&](JS&& m) { arm.add(std::move(m)); });
  Reader<JS, JSP> leg_reader(participant, topics::kLegJointStates, [&](JS&& m) { leg.add(std::move(m)); });
  Reader<Diag, DiagP> diag_reader(participant, topics::kDiagnostics,
                                  [&](Diag&& m) { diagnostics.add(std::move(m)); });

  const fs::path dir = o.dir / "live";
  fs::create_directories(dir);
  ChildSet children(dir, 200s);
  children.start("sensor_bridge", {kBridge, "--domain", std::to_string(domain), "--source", "imu", "--param",
                                   "imu.calibration=" + o.calibration.string(), "--param",
                                   "replay.publish_leg=true", "--param", "diagnostics.period_s=0.2"});
  auto diag = [&](const std::string& key) { return latest(diagnostics, "sensor_bridge")[key]; };
  ASSERT_TRUE(children.wait_until(
      [&] { return arm_reader.matched() >= 1 && leg_reader.matched() >= 1 && diag("imu_phase") == "n_pose"; },
      30s, "the bridge's writers and its imu source"));
  // Every one of the six IMU topics has the bridge's reader before the first message goes.
  Child& play = children.start("play", {kRehab, "play", o.bag.string(), "--domain", std::to_string(domain),
                                        "--rate", "2", "--min-subscribers", "1", "--wait-timeout", "30"});
  const std::optional<int> played = play.wait_for_exit(std::chrono::milliseconds(150000));
  ASSERT_EQ(played.value_or(-1), 0) << read_text(dir / "play.log");
  children.forget_last();  // play's end is no failure of the waits below
  ASSERT_TRUE(children.wait_until(
      [&] {
        return diag("imu_samples_shank") != "" && std::stoull(diag("imu_sets_complete")) +
                                                          std::stoull(diag("imu_sets_dropped_missing")) +
                                                          std::stoull(diag("imu_sets_dropped_lagging")) >=
                                                      want.size() - 1;
      },
      20s, "the bridge's count of every sample set"));
  // The last set waits for nothing (every segment has it): all of them complete, none dropped.
  EXPECT_EQ(diag("imu_sets_dropped_missing"), "0") << read_text(dir / "sensor_bridge.log");
  EXPECT_EQ(diag("imu_sets_dropped_lagging"), "0");
  EXPECT_EQ(diag("imu_sets_complete"), std::to_string(want.size()));
  EXPECT_EQ(diag("imu_orientation_forearm"), "rig fusion");  // the synthetic driver gives no orientation
  EXPECT_EQ(diag("imu_phase"), "tracking");
  ASSERT_TRUE(children.wait_until([&] { return arm.size() >= std::stoull(diag("imu_samples_published")); },
                                  10s, "every published arm sample"));

  const std::vector<JS> got_arm = arm.items();
  const std::vector<JS> got_leg = leg.items();
  ASSERT_FALSE(got_arm.empty());
  ASSERT_EQ(got_arm.size(), got_leg.size());
  std::size_t compared = 0, first = want.size();
  for (std::size_t i = 0; i < got_arm.size(); ++i) {
    const JS& a = got_arm[i];
    const JS& l = got_leg[i];
    if (is_end_of_stream(a)) continue;
    // Stamps count from the first sample set: at 100 Hz, sample k is stamped k * 10 ms exactly.
    const std::int64_t ns =
        static_cast<std::int64_t>(a.header().stamp().sec()) * 1'000'000'000 + a.header().stamp().nanosec();
    ASSERT_EQ(ns % 10'000'000, 0) << "message " << i;
    const auto k = static_cast<std::size_t>(ns / 10'000'000);
    ASSERT_LT(k, want.size());
    first = std::min(first, k);
    ASSERT_EQ(a.position().size(), 2u);
    ASSERT_EQ(l.position().size(), 2u);
    ASSERT_EQ(a.name()[0], "right_shoulder_flexion");
    ASSERT_EQ(l.name()[1], "left_knee_flexion");
    ASSERT_TRUE(same_bits(a.position()[0], deg_to_wire(want.angle(Channel::kShoulder)[k]))) << "sample " << k;
    ASSERT_TRUE(same_bits(a.position()[1], deg_to_wire(want.angle(Channel::kElbow)[k]))) << "sample " << k;
    ASSERT_TRUE(same_bits(l.position()[0], deg_to_wire(want.angle(Channel::kHip)[k]))) << "sample " << k;
    ASSERT_TRUE(same_bits(l.position()[1], deg_to_wire(want.angle(Channel::kKnee)[k]))) << "sample " << k;
    ++compared;
  }
  // From the N-pose's end (the heading alignment, a little under 3 s in) to the bag's last sample, each once.
  EXPECT_GT(first, 200u);
  EXPECT_LT(first, 300u);
  EXPECT_EQ(compared, want.size() - first);
  std::printf("compared %zu live samples (from sample %zu) with rehab imu angles: bit for bit\n", compared,
              first);
}

TEST(DdsImu, ABadCalibrationIsRefusedAtConfigureNamingTheFileAndField) {
  const int domain = 85 + static_cast<int>(getpid() % 5);
  const Offline& o = offline();
  ASSERT_TRUE(fs::exists(o.calibration));
  const std::string good = read_text(o.calibration);
  const fs::path dir = o.dir / "refusals";
  fs::create_directories(dir);
  struct Case {
    std::string name, content, want;
    std::vector<std::string> extra;
  };
  const std::string other_side =
      std::regex_replace(good, std::regex("side: right-arm-left-leg"), "side: left-arm-right-leg");
  const std::string bad_rate = std::regex_replace(good, std::regex("rate_hz: [0-9.]+"), "rate_hz: -5");
  const std::string bad_axis =
      std::regex_replace(good, std::regex("lateral_in_sensor: \\[[^\\]]*\\]"), "lateral_in_sensor: [1, 2]");
  const std::string old =
      std::regex_replace(good, std::regex("recording_start_ns: [0-9]+"), "recording_start_ns: 1000000000");
  const std::vector<Case> cases = {
      {"missing", "", "missing.yaml: no such calibration file", {}},
      {"rate", bad_rate, "rate.yaml: rate_hz: must be a number in (0, 10000]", {}},
      {"axis", bad_axis, "axis.yaml: sensors.thorax.lateral_in_sensor: must be a list of 3 numbers", {}},
      {"side",
       other_side,
       "side.yaml: side: left-arm-right-leg, but the bridge streams right-arm-left-leg",
       {}},
      {"stale", old, "stale.yaml: stale: provenance.recording_start_ns is", {}},
      {"topic",
       good,
       "parameter 'imu.topics.forearm': 'imu/forearm' is not a ROS topic name",
       {"--param", "imu.topics.forearm=imu/forearm"}},
  };
  for (const Case& c : cases) {
    const fs::path file = dir / (c.name + ".yaml");
    if (!c.content.empty()) std::ofstream(file) << c.content;
    ChildSet children(dir, 60s);
    std::vector<std::string> args = {kBridge,
                                     "--domain",
                                     std::to_string(domain),
                                     "--source",
                                     "imu",
                                     "--param",
                                     "imu.calibration=" + file.string()};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    Child& bridge = children.start("bridge_" + c.name, args);
    const std::optional<int> status = bridge.wait_for_exit(std::chrono::milliseconds(30000));
    const std::string log = read_text(dir / ("bridge_" + c.name + ".log"));
    EXPECT_EQ(status.value_or(-1), 2) << c.name << ": " << log;
    EXPECT_NE(log.find(c.want), std::string::npos) << c.name << ": " << log;
  }
}

}  // namespace
}  // namespace rehab::components
