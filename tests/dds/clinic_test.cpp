// The clinic server (label netns, docs/COMPONENTS.md "A clinic server"): one rehab-clinic on the control
// host maps three patients, each on the DDS domain of the patient's own rig (7, 8, 9); each rig's sensor
// bridge replays a different walk from the sensor host, where this test reads each domain's setpoints.
//   - Each patient's setpoints are those `rehab evaluate` computes offline for that patient's model and walk,
//     bit for bit, one per arm sample: no sample of one patient reaches another's mapper.
//   - The third patient's model file does not exist: its mapper's configure fails, naming the file; that
//     patient's mapper alone ends (exit code 2 in the log) and the two others map on.
//   - A lifecycle shutdown on one patient's domain ends that patient's mapper alone: the other's stays
//     active (as `rehab lifecycle get` sees it); the server exits when the last has ended, with the first
//     failure's code (2).
//   - Secure rigs, each with its own keys (`rehab keys init` per rig): the server's mapper of each patient
//     authenticates with that patient's rig's identity and maps it; the other rig's operator on the same
//     domain never matches it.
// Processes run only inside the namespaces (the profiles are UDP only, no shared memory), so the domains
// are the namespaces' own.
#include <gtest/gtest.h>

#include <fstream>

#include "harness.hpp"
#include "netns.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;
using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;
using Command = rehab_msgs::msg::LifecycleCommand;
using CommandType = rehab_msgs::msg::LifecycleCommandPubSubType;
namespace LC = rehab_msgs::msg::LifecycleCommand_Constants;

const std::string kBin = REHAB_BIN_DIR;
const std::string kSensorHost = "10.213.0.1";
const std::string kControlHost = "10.213.0.2";

// One patient's rig as this test sees it from the sensor host: the walk its sensor bridge replays, the
// setpoints the clinic's mapper sends back on the patient's domain, and the reference computed offline.
struct Patient {
  std::string id;
  int domain = 0;
  std::string trial_file;
  Trial trial;
  TrialRun reference;
  fs::path model_file;
  std::unique_ptr<Participant> participant;
  Collector<JS> setpoints;
  std::atomic<int> setpoint_ends{0};
  std::unique_ptr<Reader<JS, JSP>> setpoint_reader;
  std::unique_ptr<Writer<Command, CommandType>> command;
  std::string keys;  // the rig's keys (secure rigs only)

  // The model from bandai walks `first`..`first + 6`; the walk `trial` replayed.
  Patient(std::string name, int dom, int first, int walk, const fs::path& dir)
      : id(std::move(name)), domain(dom), trial_file(bandai(walk)) {
    std::vector<Trial> calib;
    for (int i = first; i < first + 7; ++i) calib.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
    const auto model = std::make_shared<const Model>(calibration::calibrate(calib, MethodParams{}).model);
    model_file = dir / (id + ".model.yaml");
    io::save_model(*model, model_file.string());
    trial = io::load_trial(trial_file, io::LoadOptions{});
    reference = run_online(model, model->params.mode, as_received(trial));
  }
  // The rig's own keys, made as `rehab keys` makes them for a rig: its CA, and the identities this test runs.
  void make_keys(const fs::path& dir) {
    keys = (dir / ("keys-" + id)).string();
    std::vector<std::vector<std::string>> runs{{"keys", "init", keys, "--name", id}};
    for (const char* identity : {"sensor_bridge", "mapper", "operator"})
      runs.push_back({"keys", "issue", keys, identity});
    for (auto& args : runs) {
      args.insert(args.begin(), kBin + "/rehab");
      Child c("keys_" + id, args, dir / ("keys_" + id + ".log"));
      ASSERT_EQ(c.wait_for_exit(30s).value_or(-1), 0) << c.log();
    }
  }
  // This test's participant on the patient's domain, from the sensor host (as the rig's operator when the
  // rig is secure).
  void join(const RigNetwork& net) {
    RigNetwork::Inside on_sensor(net, "sensor");
    ParticipantSettings settings;
    if (!keys.empty()) settings = ParticipantSettings::secured(keys, "operator");
    settings.interfaces = {kSensorHost};
    participant = std::make_unique<Participant>(domain, "rehab_lan", settings, "rehab/clinic_test");
    // Read as `rehab record` reads (transient local): the mapper's writer may meet this reader only after
    // its first setpoints, and repairs them then; a volatile reader would have lost them for good.
    TopicSpec spec = topics::kLegSetpoints;
    spec.reader_profile = "rehab_recorder_reader";
    setpoint_reader = std::make_unique<Reader<JS, JSP>>(*participant, spec, [this](JS&& m) {
      if (is_end_of_stream(m))
        ++setpoint_ends;
      else
        setpoints.add(std::move(m));
    });
    command = std::make_unique<Writer<Command, CommandType>>(*participant, topics::kLifecycleCommand);
  }
  void send(const std::string& node, std::uint8_t transition) {
    Command c;
    c.node(node);
    c.transition(transition);
    ASSERT_TRUE(command->write(c));
  }
  // One setpoint per arm sample, in order, each with its sample's number and stamp, equal bit for bit to
  // the offline run's.
  void expect_setpoints_equal_the_offline_run() {
    const auto got = setpoints.items();
    const std::size_t n = trial.size();
    ASSERT_EQ(got.size(), n) << "patient " << id;
    std::size_t valid = 0, exact = 0;
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(parse_seq_frame_id(got[i].header().frame_id()), i) << "patient " << id << " setpoint " << i;
      ASSERT_EQ(to_seconds(got[i].header().stamp()), trial.time_s[i])
          << "patient " << id << " setpoint " << i;
      const LegSetpoint& ref = reference.setpoints[i];
      const auto& pos = got[i].position();
      ASSERT_EQ(pos.size(), ref.valid ? 2u : 0u) << "patient " << id << " setpoint " << i << " validity";
      if (!ref.valid) continue;
      ++valid;
      exact += pos[0] == deg_to_wire(ref.hip_deg) && pos[1] == deg_to_wire(ref.knee_deg);
    }
    EXPECT_GT(valid, n / 2) << "patient " << id;
    EXPECT_EQ(exact, valid) << "patient " << id << ": setpoints not bit-exact";
    EXPECT_EQ(setpoint_ends.load(), 1) << "patient " << id << ": the replay's end passed on once";
    std::printf(
        "[ figures  ] patient %s (domain %d): %zu arm samples, %zu setpoints, %zu valid, %zu bit-exact\n",
        id.c_str(), domain, n, got.size(), valid, exact);
  }
};

// The patients' rigs' sensor bridges on the sensor host, started and activated once each patient's mapper
// and this test's reader have met them; returns when every walk has been mapped to its end.
void map_every_walk(const RigNetwork& net, ChildSet& children, const std::vector<Patient*>& patients) {
  for (Patient* p : patients) {
    p->join(net);
    std::vector<std::string> args{kBin + "/rehab-sensor-bridge",
                                  "--domain",
                                  std::to_string(p->domain),
                                  "--file",
                                  p->trial_file,
                                  "--speed",
                                  "4",
                                  "--param",
                                  "lifecycle.autostart=false",
                                  "--param",
                                  "replay.min_subscribers=1",  // the mapper: the walk's first sample on
                                  "--param",
                                  "dds.participant_profile=rehab_lan",
                                  "--param",
                                  "dds.interfaces=" + kSensorHost};
    if (!p->keys.empty()) args.insert(args.end(), {"--secure", p->keys});
    children.start("sensor_bridge_" + p->id, RigNetwork::exec("sensor", args));
  }
  for (Patient* p : patients) {
    ASSERT_TRUE(
        children.wait_until([&] { return p->command->matched() >= 2 && p->setpoint_reader->matched() >= 1; },
                            40s, "patient " + p->id + "'s mapper and sensor bridge"));
    p->send("sensor_bridge", LC::CONFIGURE);
    p->send("sensor_bridge", LC::ACTIVATE);
  }
  for (Patient* p : patients)
    ASSERT_TRUE(children.wait_until(
        [&] { return p->setpoint_ends.load() >= 1; },
        std::chrono::milliseconds(static_cast<long>(p->trial.duration_s() / 4.0 * 1000.0)) + 40s,
        "patient " + p->id + "'s whole walk mapped"))
        << "patient " << p->id << ": " << p->setpoints.size() << " of " << p->trial.size() << " setpoints";
  std::this_thread::sleep_for(300ms);  // anything extra would arrive now (and fail the counts after)
}

TEST(Clinic, EachPatientIsMappedOnItsOwnDomainAndOnePatientsFailureOrShutdownEndsOnlyItsMapper) {
  RigNetwork net(/*multicast=*/true);
  const fs::path dir = fs::temp_directory_path() / ("rehab_clinic_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Patient a("bed-1", 7, 1, 8, dir), b("bed-2", 8, 2, 1, dir);
  ASSERT_NE(a.trial.size(), b.trial.size()) << "two walks of different lengths tell the patients apart";
  const fs::path missing_model = dir / "bed-3.model.yaml";  // never written
  const fs::path clinic_file = dir / "clinic.yaml";
  std::ofstream(clinic_file) << "parameters:\n"
                             << "  dds: {participant_profile: rehab_lan, interfaces: " << kControlHost
                             << "}\n"
                             << "patients:\n"
                             << "  - {id: bed-1, domain: 7, parameters: {model: {file: "
                             << a.model_file.string() << ", topic: false}}}\n"
                             << "  - {id: bed-2, domain: 8, parameters: {model: {file: "
                             << b.model_file.string() << ", topic: false}}}\n"
                             << "  - {id: bed-3, domain: 9, parameters: {model: {file: "
                             << missing_model.string() << ", topic: false}}}\n";

  ChildSet children(dir, 150s);
  Child& clinic = children.start(
      "clinic", RigNetwork::exec("control", {kBin + "/rehab-clinic", "--patients", clinic_file.string()}));
  // bed-3's mapper ends at its configure; the server runs on. Awaited before any other child starts (a
  // wait fails early when a child exits).
  const std::string bed3_ended = "rehab-clinic: patient bed-3 ended with exit code 2; the others run on";
  ASSERT_TRUE(children.wait_until([&] { return clinic.log().find(bed3_ended) != std::string::npos; }, 30s,
                                  "patient bed-3's mapper to end alone"));
  EXPECT_NE(clinic.log().find("rehab-clinic: patient bed-3: error: configure failed: "), std::string::npos)
      << clinic.log();
  EXPECT_NE(clinic.log().find(missing_model.string()), std::string::npos)
      << "the error names the missing model file\n"
      << clinic.log();

  map_every_walk(net, children, {&a, &b});
  if (::testing::Test::HasFatalFailure()) return;
  a.expect_setpoints_equal_the_offline_run();
  b.expect_setpoints_equal_the_offline_run();

  // bed-1's mapper shut down on its own domain: bed-2's stays active, the server runs on.
  a.send("mapper", LC::SHUTDOWN);
  ASSERT_TRUE(children.wait_until(
      [&] {
        return clinic.log().find("rehab-clinic: patient bed-1: active -> finalized") != std::string::npos;
      },
      20s, "patient bed-1's mapper to be finalized"));
  {
    Child get("lifecycle_get_bed-2",
              RigNetwork::exec("sensor", {kBin + "/rehab", "lifecycle", "get", "mapper", "--domain", "8",
                                          "--participant-profile", "rehab_lan", "--interfaces", kSensorHost,
                                          "--expect", "state=active", "--timeout", "20"}),
              dir / "lifecycle_get_bed-2.log");
    EXPECT_EQ(get.wait_for_exit(30s).value_or(-1), 0) << get.log() << clinic.log();
  }
  EXPECT_FALSE(clinic.poll().has_value()) << "the server ended with bed-1's mapper\n" << clinic.log();

  // The last patient's shutdown ends the server, with bed-3's failure as its exit code.
  b.send("", LC::SHUTDOWN);  // bed-2's rig: its mapper and its sensor bridge
  a.send("", LC::SHUTDOWN);  // bed-1's sensor bridge
  for (auto& c : children.all()) {
    const auto rc = c->wait_for_exit(20s);
    ASSERT_TRUE(rc.has_value()) << c->name() << " did not exit after SHUTDOWN\n" << children.logs();
    EXPECT_EQ(*rc, c->name() == "clinic" ? 2 : 0) << c->name() << "\n" << children.logs();
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(Clinic, SecureRigsEachMeetOnlyTheirOwnPatientsMapper) {
  RigNetwork net(/*multicast=*/true);
  const fs::path dir = fs::temp_directory_path() / ("rehab_clinic_secure_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Patient a("bed-1", 7, 1, 8, dir), b("bed-2", 8, 2, 1, dir);
  a.make_keys(dir);
  b.make_keys(dir);
  if (::testing::Test::HasFatalFailure()) return;
  const fs::path clinic_file = dir / "clinic.yaml";
  std::ofstream(clinic_file) << "parameters:\n"
                             << "  dds: {participant_profile: rehab_lan, interfaces: " << kControlHost
                             << "}\n"
                             << "patients:\n"
                             << "  - {id: bed-1, domain: 7, secure: " << a.keys
                             << ", parameters: {model: {file: " << a.model_file.string()
                             << ", topic: false}}}\n"
                             << "  - {id: bed-2, domain: 8, secure: " << b.keys
                             << ", parameters: {model: {file: " << b.model_file.string()
                             << ", topic: false}}}\n";
  ChildSet children(dir, 150s);
  Child& clinic = children.start(
      "clinic", RigNetwork::exec("control", {kBin + "/rehab-clinic", "--patients", clinic_file.string()}));
  // bed-2's operator on bed-1's domain: another rig's valid identity, not bed-1's CA's.
  std::unique_ptr<Participant> stranger;
  std::atomic<int> seen_by_stranger{0};
  std::unique_ptr<Reader<JS, JSP>> stranger_reader;
  {
    RigNetwork::Inside on_sensor(net, "sensor");
    ParticipantSettings settings = ParticipantSettings::secured(b.keys, "operator");
    settings.interfaces = {kSensorHost};
    stranger = std::make_unique<Participant>(a.domain, "rehab_lan", settings, "rehab/stranger");
    stranger_reader = std::make_unique<Reader<JS, JSP>>(*stranger, topics::kLegSetpoints,
                                                        [&](JS&&) { ++seen_by_stranger; });
  }
  map_every_walk(net, children, {&a, &b});
  if (::testing::Test::HasFatalFailure()) return;
  a.expect_setpoints_equal_the_offline_run();
  b.expect_setpoints_equal_the_offline_run();
  EXPECT_EQ(stranger_reader->matched(), 0) << "another rig's operator met bed-1's mapper";
  EXPECT_EQ(seen_by_stranger.load(), 0) << "another rig's operator read bed-1's setpoints";
  EXPECT_NE(clinic.log().find("patient bed-1: domain 7, profile rehab_lan, interfaces " + kControlHost +
                              ", secure as mapper"),
            std::string::npos)
      << clinic.log();

  b.send("", LC::SHUTDOWN);
  a.send("", LC::SHUTDOWN);
  for (auto& c : children.all()) {
    const auto rc = c->wait_for_exit(20s);
    ASSERT_TRUE(rc.has_value()) << c->name() << " did not exit after SHUTDOWN\n" << children.logs();
    EXPECT_EQ(*rc, 0) << c->name() << "\n" << children.logs();
  }
  stranger_reader.reset();
  stranger.reset();
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
