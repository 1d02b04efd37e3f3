// `rehab record` / `rehab play` / `rehab evaluate BAG` with the real components on loopback (domains 30-49,
// see harness.hpp): sensor bridge (trial replay, leg on) -> mapper, all recorded; the audit loses nothing;
// the bag played back and recorded again (into MCAP) gives the same messages per topic in the same order;
// evaluate on the bag gives the figures of evaluate on the trial file, and finds the recorded setpoints equal
// to the offline replay. Then the failure paths: refusals, Ctrl-C, bad bags.
#include "rehab/bag/bag.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
#include "model_fixture.hpp"
#include "rehab/bag/rig_bag.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;
const std::string kBin = REHAB_BIN_DIR;

// The recorded data of every topic of a bag, in the bag's order.
std::map<std::string, std::vector<std::vector<std::uint8_t>>> payloads(const fs::path& dir) {
  const bag::BagReader r(dir.string());
  std::map<std::int64_t, std::string> names;
  for (const auto& t : r.info().topics) names[t.id] = t.name;
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> out;
  for (const auto& m : r.messages()) out[names.at(m.topic_id)].push_back(m.data);
  return out;
}

// The JSON path of the first value of `a` and `b` that differs (numbers: by more than `relative` of the
// larger magnitude, 1e-12 absolute near zero), or "" when none does.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, double relative,
                             const std::string& path = "") {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    return std::abs(x - y) <= std::max(1e-12, relative * std::max(std::abs(x), std::abs(y)))
               ? ""
               : path + ": " + a.dump() + " vs " + b.dump();
  }
  if (a.type() != b.type()) return path + ": " + a.dump() + " vs " + b.dump();
  if (a.is_object()) {
    if (a.size() != b.size())
      return path + ": " + std::to_string(a.size()) + " vs " + std::to_string(b.size()) + " keys";
    for (const auto& [k, v] : a.items()) {
      if (!b.contains(k)) return path + "/" + k + ": missing";
      const std::string d = first_difference(v, b.at(k), relative, path + "/" + k);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a.is_array()) {
    if (a.size() != b.size())
      return path + ": " + std::to_string(a.size()) + " vs " + std::to_string(b.size()) + " items";
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string d = first_difference(a[i], b[i], relative, path + "/" + std::to_string(i));
      if (!d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : path + ": " + a.dump() + " vs " + b.dump();
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

// The figures of an evaluation without what names the inputs (paths, hashes, trial names of cycles).
nlohmann::json figures(nlohmann::json j) {
  std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& x) {
    if (x.is_object()) x.erase("trial");
    if (x.is_object() || x.is_array())
      for (auto& v : x) strip(v);
  };
  j.erase("per_trial");
  j.erase("model");
  j.erase("recorded_output");
  strip(j);
  return j;
}

// Runs a `rehab` command to its end; its exit status (nullopt on timeout, then killed) and output.
std::pair<std::optional<int>, std::string> run_rehab(const std::string& name, std::vector<std::string> args,
                                                     const fs::path& dir,
                                                     std::chrono::seconds timeout = 60s) {
  args.insert(args.begin(), kBin + "/rehab");
  Child c(name, args, dir / (name + ".log"));
  const auto rc = c.wait_for_exit(timeout);
  return {rc, c.log()};
}

// The latest value of `key` in the diagnostics of `node` ("rehab/<node>"), or -1.
long diagnostic(Collector<diagnostic_msgs::msg::DiagnosticArray>& c, const std::string& node,
                const std::string& key) {
  const auto values = latest(c, node);
  const auto it = values.find(key);
  return it == values.end() ? -1 : std::atol(it->second.c_str());
}

TEST(DdsBag, RecordPlayRecordAndEvaluateTheBag) {
  const int domain = 30 + static_cast<int>(getpid() % 5);  // 30-34, see harness.hpp
  const std::string dom = std::to_string(domain);
  const fs::path dir = fs::temp_directory_path() / ("rehab_bag_dds_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  std::vector<Trial> calib;
  for (int i = 1; i <= 7; ++i) calib.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
  const auto model = calibration::calibrate(calib, MethodParams{}).model;
  const fs::path model_file = dir / "model.yaml";
  io::save_model(model, model_file.string());
  const std::string trial_file = bandai(8);
  const Trial trial = io::load_trial(trial_file, io::LoadOptions{});
  const std::size_t n = trial.size();

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  Collector<diagnostic_msgs::msg::DiagnosticArray> diag;
  Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> diag_reader(
      participant, topics::kDiagnostics,
      [&](diagnostic_msgs::msg::DiagnosticArray&& a) { diag.add(std::move(a)); });
  Writer<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType> command(
      participant, topics::kLifecycleCommand);

  ChildSet children(dir, 200s);
  const std::vector<std::string> streams{"/rehab/arm/joint_states", "rt/rehab/leg/joint_states",
                                         "/rehab/leg/setpoints", "/rehab/leg/restored_cycle"};
  auto record_args = [&](const fs::path& out, std::vector<std::string> storage = {}) {
    std::vector<std::string> a{kBin + "/rehab", "record", "-o",         out.string(), "--domain", dom,
                               "--idle",        "4",      "--duration", "120"};
    a.insert(a.end(), storage.begin(), storage.end());
    a.insert(a.end(), streams.begin(), streams.end());
    return a;
  };
  const fs::path live = dir / "live";
  Child& mapper =
      // Diagnostics at 10 Hz (1 Hz by default) from the components a round waits on: the waits end sooner.
      children.start("mapper", {kBin + "/rehab-mapper", "--domain", dom, "--model", model_file.string(),
                                "--param", "diagnostics.period_s=0.1"});
  Child& record1 = children.start("record1", record_args(live));
  Child& bridge =
      children.start("sensor_bridge", {kBin + "/rehab-sensor-bridge", "--domain", dom, "--file", trial_file,
                                       "--speed", "4", "--param", "lifecycle.autostart=false", "--param",
                                       "replay.publish_leg=true", "--param", "replay.min_subscribers=1"});
  auto logs = [&] { return children.logs(); };
  ASSERT_TRUE(children.wait_until([&] { return command.matched() >= 2; }, 30s,
                                  "the bridge's and mapper's "
                                  "command readers"));
  rehab_msgs::msg::LifecycleCommand c;
  c.node("sensor_bridge");
  c.transition(rehab_msgs::msg::LifecycleCommand_Constants::CONFIGURE);
  ASSERT_TRUE(command.write(c));
  // Start only once the recorder and the mapper read the bridge's streams and the recorder the mapper's.
  ASSERT_TRUE(children.wait_until(
      [&] {
        return diagnostic(diag, "sensor_bridge", "arm_subscribers") >= 2 &&
               diagnostic(diag, "sensor_bridge", "leg_subscribers") >= 1 &&
               diagnostic(diag, "mapper", "setpoint_subscribers") >= 1;
      },
      30s, "the recorder's and the mapper's subscriptions"));
  c.transition(rehab_msgs::msg::LifecycleCommand_Constants::ACTIVATE);
  ASSERT_TRUE(command.write(c));
  const auto rc1 =
      record1.wait_for_exit(std::chrono::seconds(static_cast<long>(trial.duration_s() / 4.0) + 60));
  ASSERT_TRUE(rc1.has_value()) << "record did not stop by --idle\n" << logs();
  ASSERT_EQ(*rc1, 0) << logs();
  EXPECT_NE(record1.log().find("Bag written to " + live.string()), std::string::npos) << record1.log();
  bridge.signal(SIGTERM);
  mapper.signal(SIGTERM);
  EXPECT_EQ(bridge.wait_for_exit(15s), 0) << logs();
  EXPECT_EQ(mapper.wait_for_exit(15s), 0) << logs();

  // Nothing lost: one message per arm sample on each stream, then the stream's end of stream (the replay
  // ended normally), and the audit says so.
  const auto first = payloads(live);
  for (const char* topic : {"/rehab/arm/joint_states", "/rehab/leg/joint_states", "/rehab/leg/setpoints"}) {
    const auto& msgs = first.at(topic);
    ASSERT_EQ(msgs.size(), n + 1) << topic;
    using JS = sensor_msgs::msg::JointState;
    EXPECT_TRUE(
        is_end_of_stream(bag::from_cdr<sensor_msgs::msg::JointStatePubSubType, JS>(msgs.back(), topic)))
        << topic << ": the last message is the end of stream";
    EXPECT_FALSE(
        is_end_of_stream(bag::from_cdr<sensor_msgs::msg::JointStatePubSubType, JS>(msgs[n - 1], topic)));
  }
  EXPECT_GT(first.at("/rehab/leg/restored_cycle").size(), 0u);
  std::ifstream audit_file(live / "audit.yaml");
  const std::string audit((std::istreambuf_iterator<char>(audit_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(audit.find("lost: false"), std::string::npos) << audit;
  EXPECT_NE(audit.find("first_seq: 0\n  last_seq: " + std::to_string(n - 1) + "\n  missing: 0"),
            std::string::npos)
      << audit;
  const auto [info_rc, info] = run_rehab("info", {"bag", "info", live.string()}, dir);
  EXPECT_EQ(info_rc, 0) << info;
  EXPECT_NE(info.find("Topic: /rehab/arm/joint_states | Type: sensor_msgs/msg/JointState | Count: " +
                      std::to_string(n + 1)),
            std::string::npos)
      << info;

  EXPECT_NE(info.find("Angle unit:        rad (recorded in the bag)"), std::string::npos) << info;

  // Play it back (x4) into a second recorder, MCAP this time: the same messages per topic, in the same order.
  const fs::path replayed = dir / "replayed";
  Child& record2 =
      children.start("record2", record_args(replayed, {"--storage", "mcap", "--compression", "lz4"}));
  Child& play = children.start("play", {kBin + "/rehab", "play", live.string(), "--domain", dom, "--rate",
                                        "4", "--min-subscribers", "1", "--wait-timeout", "30"});
  const auto play_rc =
      play.wait_for_exit(std::chrono::seconds(static_cast<long>(trial.duration_s() / 4.0) + 60));
  ASSERT_TRUE(play_rc.has_value()) << play.log();
  EXPECT_EQ(*play_rc, 0) << play.log();
  EXPECT_EQ(play.log().find("warning"), std::string::npos) << play.log();
  const auto rc2 = record2.wait_for_exit(30s);
  ASSERT_TRUE(rc2.has_value()) << record2.log();
  ASSERT_EQ(*rc2, 0) << record2.log();
  ASSERT_TRUE(fs::is_regular_file(replayed / "replayed_0.mcap")) << record2.log();
  const auto second = payloads(replayed);
  ASSERT_EQ(second.size(), first.size());
  for (const auto& [topic, data] : first) {
    ASSERT_EQ(second.at(topic).size(), data.size()) << topic;
    for (std::size_t i = 0; i < data.size(); ++i)
      ASSERT_EQ(second.at(topic)[i], data[i]) << topic << " message " << i;
  }

  // evaluate on the bag = evaluate on the trial file; the recorded setpoints = the offline replay.
  const auto [ef_rc, ef_log] = run_rehab(
      "eval_file",
      {"evaluate", "--model", model_file.string(), trial_file, "--json", (dir / "file.json").string()}, dir);
  ASSERT_EQ(ef_rc, 0) << ef_log;
  for (const fs::path& b : {live, replayed}) {
    const fs::path json = dir / (b.filename().string() + ".json");
    const auto [eb_rc, eb_log] =
        run_rehab("eval_" + b.filename().string(),
                  {"evaluate", "--model", model_file.string(), b.string(), "--json", json.string()}, dir);
    ASSERT_EQ(eb_rc, 0) << eb_log;
    const nlohmann::json from_bag = read_json(json), from_file = read_json(dir / "file.json");
    // Equal up to the radians' round trip of the angles (an ulp or so each, docs/TOPICS.md), which the
    // sub-sample peak timing of the phase errors magnifies to about 1e-8 of their value.
    EXPECT_EQ(first_difference(figures(from_bag), figures(from_file), 1e-6), "") << b;
    EXPECT_EQ(from_bag["recorded_output"]["all_equal_offline_replay"], true) << eb_log;
    EXPECT_EQ(from_bag["per_trial"][0]["recorded_output"]["setpoints"], n);
    EXPECT_NE(eb_log.find("equal bit for bit to the offline replay"), std::string::npos) << eb_log;
  }
  {  // the same bag without its marker (as `ros2 bag record` would make it): read as radians when told so;
     // an option that contradicts a marker is refused, naming both units
    const fs::path unmarked = dir / "unmarked";
    fs::copy(live, unmarked, fs::copy_options::recursive);
    bag::BagInfo stripped = bag::BagReader(unmarked.string()).info();
    stripped.angle_unit_recorded = false;
    bag::write_metadata_file(stripped, fs::path(stripped.db_file).filename().string());
    ASSERT_FALSE(bag::BagReader(unmarked.string()).info().angle_unit_recorded);
    const fs::path json = dir / "unmarked.json";
    const auto [u_rc, u_log] = run_rehab("eval_unmarked",
                                         {"evaluate", "--model", model_file.string(), unmarked.string(),
                                          "--angle-unit", "rad", "--json", json.string()},
                                         dir);
    ASSERT_EQ(u_rc, 0) << u_log;
    EXPECT_EQ(first_difference(figures(read_json(json)), figures(read_json(dir / "file.json")), 1e-6), "");
    EXPECT_EQ(read_json(json)["recorded_output"]["all_equal_offline_replay"], true) << u_log;
    const auto [c_rc, c_log] =
        run_rehab("eval_contradicted",
                  {"evaluate", "--model", model_file.string(), live.string(), "--angle-unit", "deg"}, dir);
    EXPECT_EQ(c_rc, 2) << c_log;
    EXPECT_NE(c_log.find("the bag's unit marker says its angles are in rad, but deg was given"),
              std::string::npos)
        << c_log;
  }
  const auto [rp_rc, rp_log] = run_rehab(
      "report", {"report", "--model", model_file.string(), live.string(), "-o", (dir / "report").string()},
      dir, 120s);
  EXPECT_EQ(rp_rc, 0) << rp_log;
  ASSERT_TRUE(fs::exists(dir / "report" / "index.html")) << rp_log;
  {  // the page says how the live output compares with the offline replay
    std::ifstream page_file(dir / "report" / "index.html");
    const std::string page((std::istreambuf_iterator<char>(page_file)), std::istreambuf_iterator<char>());
    EXPECT_NE(page.find("recorded live output"), std::string::npos);
    EXPECT_NE(page.find(std::to_string(n) + " setpoints"), std::string::npos);
    EXPECT_NE(page.find("equal bit for bit to the offline replay in whole-cycle mode"), std::string::npos);
  }
  if (!HasFailure()) fs::remove_all(dir);
}

// The recorder loses nothing from a session's first sample, whichever of it and the session's writer starts
// first and however close together (docs/RELIABILITY.md "The recorder loses nothing"). Discovery is not
// symmetric: a writer that waits for a subscriber (`rehab play --min-subscribers 1`, as the sensor bridge's
// replay.min_subscribers) may match the recorder's reader, and start, before the recorder has matched it
// back; the recorder's transient-local reader has them repaired from the writer's history (a volatile one
// only those written after the writer matched it: the demo's loss, the next test). The writer is `rehab play`
// of a crafted 4 s session (400 arm samples and 400 setpoints, seq 0..399, at x4: 1 s, more samples than a
// writer's 200-sample history, so a repair that came too late would show as samples missing), the recorder
// stops at --count 800. 50 rounds in five orders and timings; each bag's sequence audit must run from seq 0
// to 399 on both topics with nothing missing.
TEST(DdsBag, RecorderStartedInAnyOrderRecordsTheSessionWhole) {
  const int domain = 35 + static_cast<int>(getpid() % 5);  // 35-39, see harness.hpp
  const std::string dom = std::to_string(domain);
  const fs::path dir = fs::temp_directory_path() / ("rehab_bag_dds_order_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  constexpr int kSamples = 400;
  const fs::path session = dir / "session";
  {
    bag::WriterOptions wo;
    wo.angle_unit = "rad";
    bag::BagWriter w(session.string(), wo);
    const auto arm =
        w.add_topic({"/rehab/arm/joint_states", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""});
    const auto setpoints =
        w.add_topic({"/rehab/leg/setpoints", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""});
    for (int i = 0; i < kSamples; ++i) {
      sensor_msgs::msg::JointState m;
      m.header().frame_id("seq=" + std::to_string(i));
      m.name({"right_shoulder_flexion", "right_elbow_flexion"});
      m.position({0.01 * i, 0.5});
      const std::int64_t t = 1'000'000'000LL + 10'000'000LL * i;
      w.write(arm, t, bag::to_cdr<sensor_msgs::msg::JointStatePubSubType>(m));
      m.name({"left_hip_flexion", "left_knee_flexion"});
      w.write(setpoints, t + 1'000'000LL, bag::to_cdr<sensor_msgs::msg::JointStatePubSubType>(m));
    }
  }
  const std::vector<std::string> kOrders{"recorder first, ready", "writer first", "writer 300 ms before",
                                         "together", "recorder up to 200 ms before"};
  // 50 rounds took 199 s on a 2-core machine loaded by other builds (about 4 s a round of process start-up
  // and discovery); the watchdog leaves room for that, below the ctest timeout.
  ChildSet children(dir, 330s);
  std::vector<std::string> failures;
  std::vector<double> round_s(kOrders.size(), 0.0);
  const auto test_start = SteadyClock::now();
  for (int round = 0; round < 50 && !HasFailure(); ++round) {
    const std::size_t order = static_cast<std::size_t>(round) % kOrders.size();
    const auto round_start = SteadyClock::now();
    const fs::path out = dir / ("r" + std::to_string(round));
    const std::vector<std::string> record{kBin + "/rehab",
                                          "record",
                                          "-o",
                                          out.string(),
                                          "--domain",
                                          dom,
                                          "--count",
                                          "800",
                                          "--idle",
                                          "3",
                                          "--duration",
                                          "30",
                                          "/rehab/arm/joint_states",
                                          "/rehab/leg/setpoints"};
    const std::vector<std::string> play{
        kBin + "/rehab",     "play", session.string(), "--domain", dom, "--rate", "4",
        "--min-subscribers", "1",    "--wait-timeout", "30"};
    const std::string n = std::to_string(round);
    Child* recorder = nullptr;
    Child* writer = nullptr;
    switch (order) {
      case 0:
        recorder = &children.start("record_" + n, record);
        ASSERT_TRUE(
            children.wait_until([&] { return recorder->log().find("Recording") != std::string::npos; }, 20s,
                                "the recorder's readers"));
        writer = &children.start("play_" + n, play);
        break;
      case 1:
        writer = &children.start("play_" + n, play);
        recorder = &children.start("record_" + n, record);
        break;
      case 2:
        writer = &children.start("play_" + n, play);
        std::this_thread::sleep_for(300ms);
        recorder = &children.start("record_" + n, record);
        break;
      case 3:
        recorder = &children.start("record_" + n, record);
        writer = &children.start("play_" + n, play);
        break;
      default:
        recorder = &children.start("record_" + n, record);
        std::this_thread::sleep_for(std::chrono::milliseconds((round * 37) % 200));
        writer = &children.start("play_" + n, play);
        break;
    }
    const auto record_rc = recorder->wait_for_exit(40s);
    const auto play_rc = writer->wait_for_exit(20s);
    ASSERT_TRUE(record_rc.has_value()) << "round " << round << ": the recorder did not stop\n"
                                       << children.logs();
    ASSERT_TRUE(play_rc.has_value()) << "round " << round << ": play did not end\n" << children.logs();
    std::ifstream audit_file(out / "audit.yaml");
    const std::string audit((std::istreambuf_iterator<char>(audit_file)), std::istreambuf_iterator<char>());
    const std::string whole = "first_seq: 0\n  last_seq: " + std::to_string(kSamples - 1) + "\n  missing: 0";
    std::size_t whole_topics = 0;
    for (std::size_t at = audit.find(whole); at != std::string::npos; at = audit.find(whole, at + 1))
      ++whole_topics;
    if (*record_rc != 0 || *play_rc != 0 || whole_topics != 2 ||
        audit.find("lost: false") == std::string::npos)
      failures.push_back("round " + n + " (" + kOrders[order] + "): record exit " +
                         std::to_string(*record_rc) + ", play exit " + std::to_string(*play_rc) + "\n" +
                         recorder->log() + writer->log());
    round_s[order] += std::chrono::duration<double>(SteadyClock::now() - round_start).count();
    // Both ended: no longer children that wait_until must watch.
    children.all().clear();
  }
  const double total = std::chrono::duration<double>(SteadyClock::now() - test_start).count();
  std::printf("[ figures  ] 50 rounds in %.1f s; seconds per round by order:", total);
  for (std::size_t o = 0; o < kOrders.size(); ++o)
    std::printf(" %s %.2f;", kOrders[o].c_str(), round_s[o] / 10);
  std::printf(" rounds not whole: %zu\n", failures.size());
  for (const std::string& f : failures) ADD_FAILURE() << f;
  if (!HasFailure()) fs::remove_all(dir);
}

// The demo's session layout, whole from every stream's first sample (docs/RELIABILITY.md "The recorder loses
// nothing"). What `tools/rig demo` met, and the start-order test above did not reproduce: seven participants,
// among them a calibration component that stays up through the training sessions with readers of the arm
// and leg streams. A replay that waits for 2 arm subscribers besides the console (the mapper and the
// recorder) is then satisfied by the calibration component and the recorder while the sensor bridge has not
// matched the mapper yet: the mapper's reader is volatile, so the samples written before that match are
// never sent to it, and the session's setpoints begin late (seq 35 in the demo; the recorder, transient
// local, has the arm stream whole). And an actuator bridge started before the recorder may have written
// more than its 200-sample history before the recorder matches it (the bag's actuator states then start
// late, Fast DDS reports the rest lost: `rehab record` exit 4). The layout here is the demo's, with both
// fixed as the demo does now: the recorder first (its readers made), then a fresh actuator bridge, the mapper
// reconfigured (its setpoint writer made anew) and matched by both, then the replay waiting for every reader
// of its streams, the calibration component's included. 50 rounds; every round's record must exit 0 with
// the arm, leg and setpoint streams from seq 0 to the trial's last and the actuator's streams from seq 0,
// nothing missing.
TEST(DdsBag, DemoSessionLayoutRecordsEveryStreamFromItsFirstSample) {
  const int domain = 45 + static_cast<int>(getpid() % 5);  // 45-49, see harness.hpp
  const std::string dom = std::to_string(domain);
  const fs::path dir = fs::temp_directory_path() / ("rehab_bag_dds_layout_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path model_file = seven_walk_model(dir / "model.yaml");
  const std::string trial_file = bandai(8);
  const std::size_t n = io::load_trial(trial_file, io::LoadOptions{}).size();

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  Collector<diagnostic_msgs::msg::DiagnosticArray> diag;
  Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> diag_reader(
      participant, topics::kDiagnostics,
      [&](diagnostic_msgs::msg::DiagnosticArray&& a) { diag.add(std::move(a)); });
  Writer<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType> command(
      participant, topics::kLifecycleCommand);
  auto send = [&](const std::string& node, std::uint8_t transition) {
    rehab_msgs::msg::LifecycleCommand c;
    c.node(node);
    c.transition(transition);
    ASSERT_TRUE(command.write(c));
  };
  // The values of `key` in the diagnostics of `node` published after the first `from` messages, in order (a
  // value from before a round's processes were started says nothing about them).
  auto fresh = [&](std::size_t from, const std::string& node, const std::string& key) {
    std::vector<std::string> values;
    const auto items = diag.items();
    for (std::size_t i = from; i < items.size(); ++i)
      for (const auto& st : items[i].status())
        if (st.name() == "rehab/" + node)
          for (const auto& kv : st.values())
            if (kv.key() == key) values.push_back(kv.value());
    return values;
  };
  auto last = [](const std::vector<std::string>& v) { return v.empty() ? std::string() : v.back(); };

  // 50 rounds of 6-10 s (a 2.1 s replay at x4, the recorder's 1 s idle stop, process start-up, discovery and
  // the waits) on a loaded 2-core machine; the watchdog stays below the ctest timeout.
  ChildSet children(dir, 580s);
  // Up for the whole test, as in the demo: the calibration component (arm and leg readers, not collecting)
  // and the mapper, reconfigured at each round.
  children.start("calibration", {kBin + "/rehab-calibration", "--domain", dom, "--model",
                                 (dir / "calibrated.yaml").string()});
  // Diagnostics at 10 Hz (1 Hz by default) from the components a round waits on: the waits end sooner.
  children.start("mapper", {kBin + "/rehab-mapper", "--domain", dom, "--model", model_file.string(),
                            "--param", "diagnostics.period_s=0.1"});
  ASSERT_TRUE(children.wait_until([&] { return command.matched() >= 2; }, 30s,
                                  "the calibration's and mapper's command readers"));
  ASSERT_TRUE(children.wait_until([&] { return last(fresh(0, "mapper", "state")) == "active"; }, 30s,
                                  "the mapper's activation"));
  const std::size_t resident = children.all().size();
  namespace C = rehab_msgs::msg::LifecycleCommand_Constants;
  std::vector<std::string> failures;
  const auto test_start = SteadyClock::now();
  for (int round = 0; round < 50 && !HasFailure(); ++round) {
    const std::string r = std::to_string(round);
    const fs::path out = dir / ("r" + r);
    if (round > 0) {  // a new session starts the mapper from rest: a new setpoint writer
      const std::size_t from = diag.size();
      send("mapper", C::DEACTIVATE);
      send("mapper", C::CLEANUP);
      send("mapper", C::CONFIGURE);
      send("mapper", C::ACTIVATE);
      ASSERT_TRUE(children.wait_until(
          [&] {
            const auto states = fresh(from, "mapper", "state");  // published at every transition
            return std::find(states.begin(), states.end(), "unconfigured") != states.end() &&
                   last(states) == "active";
          },
          30s, "round " + r + ": the mapper reconfigured"));
    }
    Child& record = children.start(
        "record_" + r, {kBin + "/rehab", "record", "-o", out.string(), "--domain", dom, "--idle", "1",
                        "--duration", "60", "rt/rehab/arm/joint_states", "rt/rehab/leg/joint_states",
                        "rt/rehab/leg/setpoints", "rt/rehab/leg/restored_cycle",
                        "rt/rehab/actuator/joint_states", "rt/rehab/actuator/safety", "rt/diagnostics"});
    ASSERT_TRUE(children.wait_until([&] { return record.log().find("Recording") != std::string::npos; }, 20s,
                                    "round " + r + ": the recorder's readers"));
    // The actuator bridge publishes from its configuration on and waits for nobody: it is configured only
    // once its safety writer has matched the recorder, activated once its state writer has too.
    std::size_t from = diag.size();
    Child& actuator =
        children.start("actuator_" + r, {kBin + "/rehab-actuator-bridge", "--domain", dom, "--param",
                                         "lifecycle.autostart=false", "--param", "diagnostics.period_s=0.1"});
    auto at_least = [&](const std::string& node, const std::string& key, int count) {
      const std::string v = last(fresh(from, node, key));
      return !v.empty() && std::atoi(v.c_str()) >= count;
    };
    ASSERT_TRUE(children.wait_until([&] { return at_least("actuator_bridge", "safety_subscribers", 1); }, 30s,
                                    "round " + r + ": the recorder's match of the actuator's safety writer"));
    send("actuator_bridge", C::CONFIGURE);
    ASSERT_TRUE(children.wait_until(
        [&] {
          return last(fresh(from, "actuator_bridge", "state")) == "inactive" &&
                 at_least("actuator_bridge", "state_subscribers", 1);
        },
        30s, "round " + r + ": the recorder's match of the actuator's state writer"));
    send("actuator_bridge", C::ACTIVATE);
    from = diag.size();
    // The setpoints' readers: the actuator bridge and the recorder, as the demo's `--expect
    // setpoint_subscribers`.
    ASSERT_TRUE(children.wait_until(
        [&] {
          return at_least("mapper", "setpoint_subscribers", 2) &&
                 last(fresh(from, "actuator_bridge", "state")) == "active";
        },
        30s, "round " + r + ": the setpoint subscribers"));
    // Every reader of the streams counted: arm = mapper, recorder, calibration; leg = recorder, calibration.
    Child& replay = children.start(
        "replay_" + r, {kBin + "/rehab-sensor-bridge", "--domain", dom, "--file", trial_file, "--speed", "4",
                        "--param", "replay.exit_when_done=true", "--param", "replay.publish_leg=true",
                        "--param", "replay.min_subscribers=3", "--param", "replay.min_leg_subscribers=2",
                        "--param", "replay.wait_timeout_s=30"});
    const auto record_rc = record.wait_for_exit(40s);
    const auto replay_rc = replay.wait_for_exit(20s);
    actuator.signal(SIGINT);
    const auto actuator_rc = actuator.wait_for_exit(20s);
    ASSERT_TRUE(record_rc && replay_rc && actuator_rc) << "round " << r << ": a process did not end\n"
                                                       << children.logs();
    std::ifstream audit_file(out / "audit.yaml");
    const std::string audit((std::istreambuf_iterator<char>(audit_file)), std::istreambuf_iterator<char>());
    // The audit block of `topic` (up to the next "- topic:").
    auto block = [&](const std::string& topic) {
      const std::size_t at = audit.find("- topic: " + topic + "\n");
      if (at == std::string::npos) return std::string();
      return audit.substr(at, audit.find("- topic:", at + 1) - at);
    };
    std::string wrong;
    const std::string whole = "first_seq: 0\n  last_seq: " + std::to_string(n - 1) + "\n  missing: 0\n";
    for (const char* topic : {"/rehab/arm/joint_states", "/rehab/leg/joint_states", "/rehab/leg/setpoints"})
      if (block(topic).find(whole) == std::string::npos) wrong += std::string(" ") + topic;
    for (const char* topic : {"/rehab/actuator/joint_states", "/rehab/actuator/safety"}) {
      const std::string b = block(topic);
      if (b.find("first_seq: 0\n") == std::string::npos || b.find("  missing: 0\n") == std::string::npos)
        wrong += std::string(" ") + topic;
    }
    if (*record_rc != 0 || *replay_rc != 0 || !wrong.empty() ||
        audit.find("lost: false") == std::string::npos)
      failures.push_back("round " + r + ": record exit " + std::to_string(*record_rc) + ", replay exit " +
                         std::to_string(*replay_rc) + ", not whole:" + wrong + "\n" + record.log() +
                         replay.log());
    // Ended: no longer children that wait_until must watch.
    children.all().resize(resident);
  }
  const double total = std::chrono::duration<double>(SteadyClock::now() - test_start).count();
  std::printf(
      "[ figures  ] 50 rounds of the demo's session layout in %.1f s (%.2f s a round); rounds not "
      "whole: %zu\n",
      total, total / 50, failures.size());
  for (const std::string& f : failures) ADD_FAILURE() << f;
  send("", C::SHUTDOWN);
  for (auto& c : children.all()) EXPECT_EQ(c->wait_for_exit(20s), 0) << c->name() << "\n" << c->log();
  if (!HasFailure()) fs::remove_all(dir);
}

void corrupt(const fs::path& db, const std::string& statement) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(h, statement.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(h);
}

TEST(DdsBag, RefusalsCtrlCAndBadBags) {
  const int domain = 40 + static_cast<int>(getpid() % 5);  // 40-44, see harness.hpp
  const std::string dom = std::to_string(domain);
  const fs::path dir = fs::temp_directory_path() / ("rehab_bag_dds_fail_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Watchdog watchdog(120s);

  auto [rc, out] = run_rehab("unknown", {"record", "-o", (dir / "x").string(), "/rehab/nothing"}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("topic '/rehab/nothing' is not a rehab-rig topic"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "x"));
  std::tie(rc, out) = run_rehab("exists", {"record", "-o", dir.string(), "/rehab/arm/joint_states"}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("already exists"), std::string::npos) << out;

  // Ctrl-C: the recorder flushes, writes metadata.yaml and the audit, exits 0.
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  Collector<sensor_msgs::msg::JointState> seen;
  Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType> arm(
      participant, topics::kArmJointStates,
      [&](sensor_msgs::msg::JointState&& m) { seen.add(std::move(m)); });
  const fs::path bag = dir / "ctrlc";
  Child record("record",
               {kBin + "/rehab", "record", "-o", bag.string(), "--domain", dom, "rt/rehab/arm/joint_states"},
               dir / "record.log");
  Child bridge("bridge",
               {kBin + "/rehab-sensor-bridge", "--domain", dom, "--file", bandai(1), "--speed", "4", "--loop",
                "--param", "replay.min_subscribers=3"},
               dir / "bridge.log");
  // --count stops at exactly N messages; the rest is "after the stop", not recorded.
  const fs::path counted = dir / "counted";
  Child record_count("record_count",
                     {kBin + "/rehab", "record", "-o", counted.string(), "--domain", dom, "--count", "57",
                      "/rehab/arm/joint_states"},
                     dir / "record_count.log");
  watchdog.watch(record.pid());
  watchdog.watch(bridge.pid());
  watchdog.watch(record_count.pid());
  const auto end = SteadyClock::now() + 40s;
  while (seen.size() < 300 && SteadyClock::now() < end) std::this_thread::sleep_for(20ms);
  ASSERT_GE(seen.size(), 300u) << bridge.log() << record.log();
  const auto count_rc = record_count.wait_for_exit(15s);
  ASSERT_TRUE(count_rc.has_value()) << record_count.log();
  EXPECT_EQ(*count_rc, 0) << record_count.log();
  EXPECT_EQ(bag::BagReader(counted.string()).info().message_count, 57u) << record_count.log();
  record.signal(SIGINT);
  const auto rec_rc = record.wait_for_exit(15s);
  ASSERT_TRUE(rec_rc.has_value()) << record.log();
  EXPECT_EQ(*rec_rc, 0) << record.log();
  bridge.signal(SIGTERM);
  EXPECT_EQ(bridge.wait_for_exit(15s), 0) << bridge.log();
  const auto recorded = bag::BagReader(bag.string());
  EXPECT_GE(recorded.info().message_count, 300u);
  EXPECT_TRUE(fs::exists(bag / "audit.yaml"));

  // Bad bags: a clear error naming the file, exit 2.
  std::tie(rc, out) = run_rehab("play_missing", {"play", (dir / "nope").string(), "--domain", dom}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("nope: not a bag folder"), std::string::npos) << out;
  const fs::path truncated = dir / "truncated";
  fs::copy(bag, truncated);
  corrupt(truncated / "ctrlc_0.db3", "UPDATE messages SET data = substr(data, 1, 30) WHERE id = 5;");
  std::tie(rc, out) = run_rehab("play_truncated", {"play", truncated.string(), "--domain", dom}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("ctrlc_0.db3: /rehab/arm/joint_states message at"), std::string::npos) << out;
  EXPECT_NE(out.find("truncated"), std::string::npos) << out;
  EXPECT_EQ(out.find("Playing"), std::string::npos) << "nothing is played from a bad bag\n" << out;
  std::tie(rc, out) =
      run_rehab("evaluate_no_leg", {"evaluate", "--leave-one-out", bag.string(), bag.string()}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("no /rehab/leg/joint_states samples"), std::string::npos) << out;
  // A bag inside a folder input is an input of its own, never skipped: evaluate reads it (and refuses it
  // for what it lacks) instead of finding "no trial file" in the folder.
  fs::create_directories(dir / "nested");
  fs::copy(bag, dir / "nested" / "inner");
  std::tie(rc, out) = run_rehab(
      "evaluate_nested", {"evaluate", "--leave-one-out", (dir / "nested").string(), bag.string()}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("no /rehab/leg/joint_states samples"), std::string::npos) << out;
  // A killed recorder's bag (no metadata.yaml) is readable again after `rehab bag reindex`.
  const fs::path unindexed = dir / "unindexed";
  fs::copy(bag, unindexed);
  fs::remove(unindexed / "metadata.yaml");
  const std::string reindex_advice = "Run `rehab bag reindex " + unindexed.string() + "`";
  std::tie(rc, out) = run_rehab("info_unindexed", {"bag", "info", unindexed.string()}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find(reindex_advice), std::string::npos) << out;
  std::tie(rc, out) = run_rehab("play_unindexed", {"play", unindexed.string(), "--domain", dom}, dir, 20s);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find(reindex_advice), std::string::npos) << out;
  EXPECT_EQ(out.find("Playing"), std::string::npos) << out;
  std::tie(rc, out) = run_rehab("reindex", {"bag", "reindex", unindexed.string()}, dir);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("Reindexed " + unindexed.string() + ": " +
                     std::to_string(recorded.info().message_count) + " messages, 1 topics"),
            std::string::npos)
      << out;
  std::tie(rc, out) = run_rehab("info_reindexed", {"bag", "info", unindexed.string()}, dir);
  EXPECT_EQ(rc, 0) << out;
  // Timestamps too far apart to pace (or to subtract in 64 bits) are refused before anything is played.
  const auto recorded_messages = bag::BagReader(bag.string()).messages();
  ASSERT_FALSE(recorded_messages.empty());
  const auto sample = recorded_messages.front().data;
  for (const std::string name : {"far", "overflow"}) {
    const fs::path b = dir / name;
    {
      bag::BagWriter w(b.string());
      const auto id =
          w.add_topic({"/rehab/arm/joint_states", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""});
      w.write(id, 0, sample);
      w.write(id, 9'000'000'000'000'000'000, sample);
    }
    // The writer refuses such a span, so the overflowing bag is crafted in the database.
    if (name == "overflow")
      corrupt(b / "overflow_0.db3", "UPDATE messages SET timestamp = -9000000000000000000 WHERE id = 1;");
    std::tie(rc, out) = run_rehab("play_" + name, {"play", b.string(), "--domain", dom}, dir, 20s);
    EXPECT_EQ(rc, 2) << out;
    EXPECT_EQ(out.find("Playing"), std::string::npos) << out;
    EXPECT_NE(out.find(name == "far" ? "too far to play" : "overflow"), std::string::npos) << out;
  }
  const fs::path foreign = dir / "foreign";
  {
    bag::BagWriter w(foreign.string());
    const auto id = w.add_topic({"/cmd_vel", "geometry_msgs/msg/Twist", "cdr", "", 0, 0, ""});
    w.write(id, 1, {0, 1, 0, 0, 1, 2, 3, 4});
  }
  std::tie(rc, out) = run_rehab("play_foreign", {"play", foreign.string(), "--domain", dom}, dir);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("topic /cmd_vel is not a rehab-rig topic"), std::string::npos) << out;
  // A bag of rehab-rig 0.1 (no unit marker) is refused rather than guessed: a ros2 bag record looks the
  // same and holds radians. Said to be degrees (--angle-unit deg), it is played in radians, as the wire
  // carries them now: a rig of today must never take its 30 deg for 30 rad.
  {
    const fs::path old = dir / "degrees_bag";
    constexpr int kOld = 20;
    {
      bag::BagWriter w(old.string());  // no angle unit: what 0.1's recorder wrote
      const auto id =
          w.add_topic({"/rehab/arm/joint_states", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""});
      for (int i = 0; i < kOld; ++i) {
        sensor_msgs::msg::JointState m;
        m.header().frame_id("seq=" + std::to_string(i));
        m.name({"right_shoulder_flexion", "right_elbow_flexion"});
        m.position({30.0 + i, 60.0});
        w.write(id, 1'000'000'000LL + 10'000'000LL * i,
                bag::to_cdr<sensor_msgs::msg::JointStatePubSubType>(m));
      }
    }
    EXPECT_EQ(bag::BagReader(old.string()).info().angle_unit, "deg");
    Collector<sensor_msgs::msg::JointState> played;
    Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType> old_reader(
        participant, topics::kArmJointStates, [&](sensor_msgs::msg::JointState&& m) {
          if (m.position().size() == 2 && std::abs(m.position()[1] - deg_to_wire(60.0)) < 1e-12)
            played.add(std::move(m));  // the played bag's, not a bridge's
        });
    std::tie(rc, out) = run_rehab("play_unmarked", {"play", old.string(), "--domain", dom}, dir, 20s);
    EXPECT_EQ(rc, 2) << out;
    EXPECT_NE(out.find("degrees_bag_0.db3: the bag does not say the unit of its joint angles"),
              std::string::npos)
        << out;
    EXPECT_NE(out.find("--angle-unit rad"), std::string::npos) << out;
    EXPECT_EQ(out.find("Playing"), std::string::npos) << out;
    std::tie(rc, out) = run_rehab(
        "play_degrees",
        {"play", old.string(), "--angle-unit", "deg", "--domain", dom, "--min-subscribers", "1"}, dir, 30s);
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("holds angles in degrees"), std::string::npos) << out;
    const auto played_by = std::chrono::steady_clock::now() + 10s;
    while (played.size() < static_cast<std::size_t>(kOld) && std::chrono::steady_clock::now() < played_by)
      std::this_thread::sleep_for(20ms);
    const auto got = played.items();
    ASSERT_EQ(got.size(), static_cast<std::size_t>(kOld)) << out;
    for (std::size_t i = 0; i < got.size(); ++i)
      EXPECT_EQ(got[i].position()[0], deg_to_wire(30.0 + static_cast<double>(i))) << i;
  }
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
