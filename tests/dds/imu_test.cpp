// Wearable IMUs into the rig with the real programs on loopback (docs/IMU.md), domains 85-89:
//   (1) the offline chain, `rehab imu synth` of a bundled BVH walk into a bag, `rehab imu calibrate` on it,
//       `rehab imu angles` into a CSV; then live, rehab-sensor-bridge with source.kind imu (the leg too:
//       replay.publish_leg, imu.reliable: nothing lost) fed by `rehab play` of the same bag: every joint
//       state published equals the offline CSV's angle at its stamp bit for bit (both run OnlineImuAngles on
//       the same samples), from the N-pose's end to the bag's end, and no sample set is dropped; the arm
//       alone (a training session) follows the offline angles within a bound (measured);
//   (2) the calibration the bridge is given: missing, malformed (a field), of the other side, or stale,
//       each refused at configure with exit 2 and a message naming the file and the field;
//   (3) the Xsens MVN stream: rehab-sensor-bridge with source.kind mvn (port 0: the bridge says which on
//       diagnostics) gets type 02 datagrams built by hand from the protocol (loopback only): the N-pose
//       gives 0 everywhere, forearm and thigh forward 90 deg at elbow, hip and knee, a sample in two parts
//       is reassembled; a short datagram, a bad magic and an out-of-order sample are counted by reason and
//       not published.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/udp_socket.hpp"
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
  const int domain = 85;  // fixed per test: ctest runs this binary's tests side by side (harness.hpp)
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
  children.start("sensor_bridge",
                 {kBridge, "--domain", std::to_string(domain), "--source", "imu", "--param",
                  "imu.calibration=" + o.calibration.string(), "--param", "replay.publish_leg=true",
                  "--param", "diagnostics.period_s=0.2", "--param", "imu.reliable=true"});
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
      20s, "the bridge's count of every sample set"))
      << [&] {
           std::string all;
           for (const auto& [k, v] : latest(diagnostics, "sensor_bridge"))
             if (k.rfind("imu_", 0) == 0) all += k + "=" + v + " ";
           return all;
         }();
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

// A training session: the arm only (no replay.publish_leg), only the arm's three topics played. The leg's
// sensors then stand still in the bridge, so a whole-body rest phase (imu_angles_online.hpp) can be found
// where offline the walking legs prevent one: the angles are not bit-equal to the CSV of all six sensors;
// measured here, bounded.
TEST(DdsImu, TheArmAloneFollowsTheOfflineAnglesClosely) {
  const int domain = 86;  // fixed per test: ctest runs this binary's tests side by side (harness.hpp)
  const Offline& o = offline();
  io::LoadOptions keep;
  keep.rate_hz = 0.0;
  const Trial want = io::read_canonical_csv(o.csv.string(), keep);
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  Collector<JS> arm;
  Collector<Diag> diagnostics;
  Reader<JS, JSP> arm_reader(participant, topics::kArmJointStates, [&](JS&& m) { arm.add(std::move(m)); });
  Reader<Diag, DiagP> diag_reader(participant, topics::kDiagnostics,
                                  [&](Diag&& m) { diagnostics.add(std::move(m)); });
  const fs::path dir = o.dir / "arm_only";
  fs::create_directories(dir);
  ChildSet children(dir, 200s);
  children.start("sensor_bridge",
                 {kBridge, "--domain", std::to_string(domain), "--source", "imu", "--param",
                  "imu.calibration=" + o.calibration.string(), "--param", "diagnostics.period_s=0.2"});
  auto diag = [&](const std::string& key) { return latest(diagnostics, "sensor_bridge")[key]; };
  ASSERT_TRUE(children.wait_until([&] { return arm_reader.matched() >= 1 && diag("imu_phase") == "n_pose"; },
                                  30s, "the bridge's writer and its imu source"));
  EXPECT_EQ(diag("imu_topic_shank"), "");  // not subscribed
  Child& play = children.start(
      "play", {kRehab, "play", o.bag.string(), "--domain", std::to_string(domain), "--rate", "2",
               "--min-subscribers", "1", "--wait-timeout", "30", "--topics", "/rehab/imu/thorax/data_raw",
               "/rehab/imu/right_upper_arm/data_raw", "/rehab/imu/right_forearm/data_raw"});
  ASSERT_EQ(play.wait_for_exit(std::chrono::milliseconds(150000)).value_or(-1), 0)
      << read_text(dir / "play.log");
  children.forget_last();
  // Best effort, as from a driver: a message lost under load drops its set (counted), and the last sets may
  // wait on one for ever; every set but a few is accounted for.
  auto accounted = [&] {
    if (diag("imu_sets_complete").empty()) return std::uint64_t{0};
    return static_cast<std::uint64_t>(std::stoull(diag("imu_sets_complete")) +
                                      std::stoull(diag("imu_sets_dropped_missing")) +
                                      std::stoull(diag("imu_sets_dropped_lagging")));
  };
  ASSERT_TRUE(children.wait_until([&] { return accounted() + 5 >= want.size(); }, 20s, "every arm set"));
  std::this_thread::sleep_for(1s);  // the last samples published reach the reader
  const std::string dropped = diag("imu_sets_dropped_missing") + " + " + diag("imu_sets_dropped_lagging");
  double worst_shoulder = 0.0, worst_elbow = 0.0;
  std::size_t compared = 0;
  for (const JS& a : arm.items()) {
    if (is_end_of_stream(a)) continue;
    const std::int64_t ns =
        static_cast<std::int64_t>(a.header().stamp().sec()) * 1'000'000'000 + a.header().stamp().nanosec();
    const auto k = static_cast<std::size_t>(ns / 10'000'000);
    ASSERT_LT(k, want.size());
    worst_shoulder =
        std::max(worst_shoulder, std::abs(wire_to_deg(a.position()[0]) - want.angle(Channel::kShoulder)[k]));
    worst_elbow =
        std::max(worst_elbow, std::abs(wire_to_deg(a.position()[1]) - want.angle(Channel::kElbow)[k]));
    ++compared;
  }
  std::printf(
      "arm only: %zu samples (sets dropped %s), max |live - offline| shoulder %.3f deg, elbow %.3f deg\n",
      compared, dropped.c_str(), worst_shoulder, worst_elbow);
  EXPECT_GT(compared, 2900u);
  EXPECT_LT(worst_shoulder, 3.0);
  EXPECT_LT(worst_elbow, 3.0);
}

TEST(DdsImu, ABadCalibrationIsRefusedAtConfigureNamingTheFileAndField) {
  const int domain = 87;  // fixed per test: ctest runs this binary's tests side by side (harness.hpp)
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

// ---- the Xsens MVN stream ----

using Bytes = std::vector<std::uint8_t>;

// The 24-byte header (big-endian): "MXTP02", uint32 sample counter, uint8 datagram counter (bit 7: last
// part), uint8 item count, uint32 time code (ms), uint8 character id, uint8 body segments (23), props 0,
// finger segments 0, 2 reserved, uint16 payload size (items * 32 for type 02).
Bytes mvn_header(std::uint32_t sample, std::uint8_t datagram_counter, std::uint8_t items,
                 std::uint32_t time_ms) {
  const std::uint16_t payload = static_cast<std::uint16_t>(items * 32);
  return {'M',
          'X',
          'T',
          'P',
          '0',
          '2',
          static_cast<std::uint8_t>(sample >> 24),
          static_cast<std::uint8_t>(sample >> 16),
          static_cast<std::uint8_t>(sample >> 8),
          static_cast<std::uint8_t>(sample),
          datagram_counter,
          items,
          static_cast<std::uint8_t>(time_ms >> 24),
          static_cast<std::uint8_t>(time_ms >> 16),
          static_cast<std::uint8_t>(time_ms >> 8),
          static_cast<std::uint8_t>(time_ms),
          0,
          23,
          0,
          0,
          0,
          0,
          static_cast<std::uint8_t>(payload >> 8),
          static_cast<std::uint8_t>(payload)};
}

// Quaternions q1..q4 (re, i, j, k) as float32 big-endian, worked by hand (IEEE 754 single):
//   1.0f        = 0x3F800000 (sign 0, exponent 127, mantissa 0)
//   0.70710677f = 0x3F3504F3 (cos 45 deg: exponent 126, mantissa 0x3504F3), -0.70710677f = 0xBF3504F3
const Bytes kIdentity = {0x3F, 0x80, 0x00, 0x00, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
// -90 deg about y (MVN's left): w = cos(-45 deg), j = sin(-45 deg); takes a hanging segment (-z) forward.
const Bytes kForward = {0x3F, 0x35, 0x04, 0xF3, 0, 0, 0, 0, 0xBF, 0x35, 0x04, 0xF3, 0, 0, 0, 0};

// One type 02 item: int32 segment id, position x y z (float32, 0: the rig reads no position), quaternion.
Bytes mvn_item(std::uint8_t segment, const Bytes& quaternion) {
  Bytes b(32, 0);
  b[3] = segment;
  for (std::size_t i = 0; i < 16 && i < quaternion.size(); ++i) b[16 + i] = quaternion[i];
  return b;
}

Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes b;
  for (const Bytes& p : parts)
    for (std::uint8_t x : p) b.push_back(x);
  return b;
}

TEST(DdsImu, TheMvnSourcePublishesHandBuiltDatagramsAndCountsTheBadOnes) {
  const int domain = 88;  // fixed per test: ctest runs this binary's tests side by side (harness.hpp)
  // The header of the first datagram, byte by byte: "MXTP02", sample 7, last part (0x80), 6 items, time
  // code 1000 ms (0x3E8), character 0, 23 segments, payload 6 * 32 = 192 (0xC0).
  const Bytes first_header = {0x4D, 0x58, 0x54, 0x50, 0x30, 0x32, 0x00, 0x00, 0x00, 0x07, 0x80, 0x06,
                              0x00, 0x00, 0x03, 0xE8, 0x00, 0x17, 0x00, 0x00, 0x00, 0x00, 0x00, 0xC0};
  ASSERT_EQ(mvn_header(7, 0x80, 6, 1000), first_header);
  // Right arm, left leg (replay.side default): T8 5, right upper arm 9, forearm 10, pelvis 1, left upper
  // leg 20, lower leg 21 (MVN's segment ids, components/mvn).
  const Bytes n_pose =
      cat({first_header, mvn_item(5, kIdentity), mvn_item(9, kIdentity), mvn_item(10, kIdentity),
           mvn_item(1, kIdentity), mvn_item(20, kIdentity), mvn_item(21, kIdentity)});
  ASSERT_EQ(n_pose.size(), 24u + 192u);
  const Bytes flexed =
      cat({mvn_header(8, 0x80, 6, 1010), mvn_item(5, kIdentity), mvn_item(9, kIdentity),
           mvn_item(10, kForward), mvn_item(1, kIdentity), mvn_item(20, kForward), mvn_item(21, kIdentity)});
  const Bytes too_short = {0x4D, 0x58, 0x54, 0x50, 0x30, 0x32, 0, 0, 0, 9};
  Bytes bad_magic = n_pose;
  bad_magic[3] = 'Q';  // "MXTQ02"
  const Bytes behind = cat({mvn_header(5, 0x80, 6, 970), mvn_item(5, kIdentity), mvn_item(9, kIdentity),
                            mvn_item(10, kIdentity), mvn_item(1, kIdentity), mvn_item(20, kIdentity),
                            mvn_item(21, kIdentity)});
  // Sample 9 in two parts: part 0 (0x00) with three items, part 1, the last (0x81), with the other three.
  const Bytes part0 = cat({mvn_header(9, 0x00, 3, 1020), mvn_item(5, kIdentity), mvn_item(9, kIdentity),
                           mvn_item(10, kIdentity)});
  const Bytes part1 = cat({mvn_header(9, 0x81, 3, 1020), mvn_item(1, kIdentity), mvn_item(20, kIdentity),
                           mvn_item(21, kIdentity)});

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  Collector<JS> arm, leg;
  Collector<Diag> diagnostics;
  Reader<JS, JSP> arm_reader(participant, topics::kArmJointStates, [&](JS&& m) { arm.add(std::move(m)); });
  Reader<JS, JSP> leg_reader(participant, topics::kLegJointStates, [&](JS&& m) { leg.add(std::move(m)); });
  Reader<Diag, DiagP> diag_reader(participant, topics::kDiagnostics,
                                  [&](Diag&& m) { diagnostics.add(std::move(m)); });
  const fs::path dir = offline().dir / "mvn";
  fs::create_directories(dir);
  ChildSet children(dir, 60s);
  children.start("sensor_bridge",
                 {kBridge, "--domain", std::to_string(domain), "--source", "mvn", "--param", "mvn.port=0",
                  "--param", "replay.publish_leg=true", "--param", "diagnostics.period_s=0.2"});
  auto diag = [&](const std::string& key) { return latest(diagnostics, "sensor_bridge")[key]; };
  ASSERT_TRUE(children.wait_until(
      [&] { return arm_reader.matched() >= 1 && leg_reader.matched() >= 1 && diag("mvn_port") != ""; }, 30s,
      "the bridge's writers and its MVN port"));
  const int port = std::stoi(diag("mvn_port"));
  ASSERT_GT(port, 0);
  UdpSocket mvn = UdpSocket::sender("127.0.0.1", static_cast<std::uint16_t>(port));
  for (const Bytes* d : std::initializer_list<const Bytes*>{&n_pose, &too_short, &flexed, &bad_magic, &behind,
                                                            &part0, &part1}) {
    ASSERT_TRUE(mvn.send(*d));
    std::this_thread::sleep_for(20ms);  // in order on loopback
  }
  ASSERT_TRUE(children.wait_until(
      [&] { return arm.size() >= 3 && leg.size() >= 3 && diag("mvn_samples_published") == "3"; }, 20s,
      "three samples published"));
  ASSERT_TRUE(children.wait_until([&] { return diag("mvn_datagrams_received") == "7"; }, 10s,
                                  "every datagram counted"));
  EXPECT_EQ(diag("mvn_dropped_too_short"), "1");
  EXPECT_EQ(diag("mvn_dropped_bad_magic"), "1");
  EXPECT_EQ(diag("mvn_dropped_out_of_order"), "1");
  EXPECT_EQ(diag("mvn_dropped_incomplete"), "0");
  const std::vector<JS> a = in_degrees(arm.items());
  const std::vector<JS> l = in_degrees(leg.items());
  ASSERT_EQ(a.size(), 3u);
  // float32 quaternions: the angles are 0 and 90 deg to float precision.
  const std::array<std::array<double, 4>, 3> want = {{{0, 0, 0, 0}, {0, 90, 90, 90}, {0, 0, 0, 0}}};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(a[i].header().frame_id(), "seq=" + std::to_string(i));
    EXPECT_EQ(a[i].header().stamp().nanosec(), 10'000'000u * i);  // MVN's time code: 1000, 1010, 1020 ms
    EXPECT_NEAR(a[i].position()[0], want[i][0], 1e-4) << i;
    EXPECT_NEAR(a[i].position()[1], want[i][1], 1e-4) << i;
    EXPECT_NEAR(l[i].position()[0], want[i][2], 1e-4) << i;
    EXPECT_NEAR(l[i].position()[1], want[i][3], 1e-4) << i;
  }
}

}  // namespace
}  // namespace rehab::components
