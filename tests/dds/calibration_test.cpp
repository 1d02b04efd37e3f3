// A calibration session over DDS, then a late-joining mapper:
//   (a) seven sensor-bridge runs (Bandai normal walks 001-007, arm and leg streams) into rehab-calibration
//       between SESSION_START and SESSION_STOP; the published model's T and b equal
//       rehab::calibration::calibrate on the same trials (loaded as the bridge loads them); an empty session
//       fails with an ERROR on diagnostics and publishes nothing;
//   (b) a mapper started after the model was published gets it (transient local) and its setpoints on trial
//       008 equal rehab::run_online with that model, bit for bit; a model published while it maps a second
//       replay is taken exactly at a cycle boundary (the mapper is rebuilt there);
//   (c) self sessions (session.kind self): the sensor bridge streams the healthy pair of walks 001-003
//       (rt/rehab/healthy/joint_states); a session with fewer cycles than self.min_cycles fails with the
//       clear ERROR and publishes nothing; the fitted one publishes calibrate_mirrored's model (mirrored
//       provenance) with the held-out quality report, and a mapper running on a population model file takes
//       it at a cycle boundary of the next replay (walk 008); with self.prior_file, the session publishes
//       calibrate_blended's blend and reports its weight and each source's held-out error.
//   (d) self-session parameters that cannot work are refused at start, naming the parameter.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
#include "rehab/calibration/blend.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/core/online_mapper.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab_msgs/msg/CalibrationModelPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;
namespace Cmd = rehab_msgs::msg::LifecycleCommand_Constants;

using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;

// The test's own participant on the rig's topics: every sample stream, the models and the diagnostics
// collected, and the command topic to drive the components.
struct Observer {
  explicit Observer(int domain)
      : participant((load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml"), domain),
                    "rehab_loopback", ParticipantSettings{}, "rehab/test") {}

  bool send(const std::string& node, std::uint8_t id) {
    rehab_msgs::msg::LifecycleCommand c;
    c.node(node);
    c.transition(id);
    return command.write(c);
  }

  Participant participant;
  Collector<JS> arm, leg, healthy, setpoints;
  Collector<rehab_msgs::msg::CalibrationModel> models;
  Collector<diagnostic_msgs::msg::DiagnosticArray> diagnostics;
  // Samples only: each walk's end of stream (the replay's end, a shutdown) is counted apart.
  std::atomic<int> ends{0};
  void add(Collector<JS>& to, JS&& m) {
    if (is_end_of_stream(m))
      ++ends;
    else
      to.add(std::move(m));
  }
  Reader<JS, JSP> arm_reader{participant, topics::kArmJointStates,
                             [this](JS&& m) { add(arm, std::move(m)); }};
  Reader<JS, JSP> leg_reader{participant, topics::kLegJointStates,
                             [this](JS&& m) { add(leg, std::move(m)); }};
  Reader<JS, JSP> healthy_reader{participant, topics::kHealthyJointStates,
                                 [this](JS&& m) { add(healthy, std::move(m)); }};
  Reader<JS, JSP> setpoint_reader{participant, topics::kLegSetpoints,
                                  [this](JS&& m) { add(setpoints, std::move(m)); }};
  Reader<rehab_msgs::msg::CalibrationModel, rehab_msgs::msg::CalibrationModelPubSubType> model_reader{
      participant, topics::kCalibrationModel,
      [this](rehab_msgs::msg::CalibrationModel&& m) { models.add(std::move(m)); }};
  Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> diag_reader{
      participant, topics::kDiagnostics,
      [this](diagnostic_msgs::msg::DiagnosticArray&& m) { diagnostics.add(std::move(m)); }};
  Writer<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType> command{
      participant, topics::kLifecycleCommand};
};

TEST(DdsCalibration, SessionPublishesCalibrateModelAndLateMapperUsesIt) {
  // 210-220, see harness.hpp.
  const int domain = 80 + static_cast<int>(getpid() % 5);  // 80-84, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_calib_test_" + std::to_string(getpid()));
  fs::create_directories(dir);

  std::vector<Trial> calib;
  std::size_t total = 0;
  for (int i = 1; i <= 7; ++i) {
    calib.push_back(as_received(io::load_trial(bandai(i), io::LoadOptions{})));  // as the bridge sends it
    total += calib.back().size();
  }
  const calibration::Result ref = calibration::calibrate(calib, MethodParams{});
  int ref_used = 0;
  for (const auto& t : ref.trials) ref_used += t.cycles_used;

  Observer rig(domain);
  Participant& participant = rig.participant;
  auto &arm = rig.arm, &leg = rig.leg, &setpoints = rig.setpoints;
  auto& models = rig.models;
  auto& diagnostics = rig.diagnostics;
  auto& model_reader = rig.model_reader;
  auto& command = rig.command;

  const std::string bin = REHAB_BIN_DIR;
  const std::string dom = std::to_string(domain);
  const fs::path model_file = dir / "model.yaml";
  ChildSet children(dir, 200s);  // long-running: calibration, later the mapper
  auto start = [&](const std::string& name, std::vector<std::string> args) -> Child& {
    return children.start(name, std::move(args));
  };
  auto logs = [&] { return children.logs(); };
  auto wait_until = [&](const std::function<bool()>& ready, std::chrono::milliseconds timeout,
                        const std::string& what) { return children.wait_until(ready, timeout, what); };
  auto send = [&](const std::string& node, std::uint8_t id) { return rig.send(node, id); };
  auto calib_diag = [&](const std::string& key) { return latest(diagnostics, "calibration")[key]; };

  start("calibration", {bin + "/rehab-calibration", "--domain", dom, "--model", model_file.string()});
  ASSERT_TRUE(wait_until([&] { return command.matched() >= 1 && model_reader.matched() >= 1; }, 30s,
                         "discovery of the calibration component"));

  // (a) An empty session: a clear error, no model, no crash.
  ASSERT_TRUE(send("calibration", Cmd::SESSION_START));
  ASSERT_TRUE(wait_until([&] { return calib_diag("session") == "collecting"; }, 10s, "session 1 started"));
  ASSERT_TRUE(send("calibration", Cmd::SESSION_STOP));
  ASSERT_TRUE(wait_until([&] { return calib_diag("sessions_failed") == "1"; }, 10s, "session 1 failing"));
  {
    std::uint8_t level = 0;
    const auto d = latest(diagnostics, "calibration", &level);
    EXPECT_EQ(level, 2);
    EXPECT_NE(d.at("__message").find("no arm samples"), std::string::npos) << d.at("__message");
  }
  EXPECT_EQ(models.size(), 0u);

  // (a) The real session: seven bridge runs, one after the other (seq starts over: one source trial each).
  ASSERT_TRUE(send("calibration", Cmd::SESSION_START));
  ASSERT_TRUE(
      wait_until([&] { return calib_diag("session_id") == "2" && calib_diag("session") == "collecting"; },
                 10s, "session 2 started"));
  std::size_t expected = 0;
  for (int i = 1; i <= 7; ++i) {
    const std::string name = "sensor_bridge_" + std::to_string(i);
    Child& bridge =
        start(name, {bin + "/rehab-sensor-bridge", "--domain", dom, "--file", bandai(i), "--speed", "10",
                     "--param", "replay.publish_leg=true", "--param", "replay.min_subscribers=2"});
    expected += calib[static_cast<std::size_t>(i - 1)].size();
    ASSERT_TRUE(wait_until([&] { return arm.size() >= expected && leg.size() >= expected; }, 60s,
                           name + " replaying its trial"));
    ASSERT_TRUE(send("sensor_bridge", Cmd::SHUTDOWN));
    const auto rc = bridge.wait_for_exit(15s);
    ASSERT_TRUE(rc.has_value()) << name << " did not exit\n" << logs();
    ASSERT_EQ(*rc, 0) << logs();
    children.forget_last();  // exited: no longer watched for early exits
  }
  ASSERT_EQ(arm.size(), total);
  ASSERT_EQ(leg.size(), total);
  ASSERT_TRUE(wait_until(
      [&] {
        return calib_diag("arm_samples") == std::to_string(total) &&
               calib_diag("leg_samples") == std::to_string(total);
      },
      15s, "the calibration component holding every sample"));
  ASSERT_TRUE(send("calibration", Cmd::SESSION_STOP));
  ASSERT_TRUE(wait_until([&] { return models.size() >= 1; }, 60s, "the published model"));

  const rehab_msgs::msg::CalibrationModel msg = models.items().front();
  EXPECT_EQ(msg.format_version(), static_cast<std::uint32_t>(Model::kFormatVersion));
  EXPECT_EQ(msg.sha256(), io::sha256_hex(msg.yaml()));
  EXPECT_FALSE(msg.created_utc().empty());
  const Model published = io::model_from_yaml(msg.yaml(), "topic");
  ASSERT_EQ(published.map.T.rows(), ref.model.map.T.rows());
  ASSERT_EQ(published.map.T.cols(), ref.model.map.T.cols());
  const double dT = (published.map.T - ref.model.map.T).cwiseAbs().maxCoeff();
  const double db = (published.map.b - ref.model.map.b).cwiseAbs().maxCoeff();
  EXPECT_LE(dT, 1e-9);
  EXPECT_LE(db, 1e-9);
  EXPECT_EQ(io::model_to_yaml(io::load_model(model_file.string())), msg.yaml()) << "file and topic differ";
  ASSERT_TRUE(wait_until([&] { return calib_diag("sessions_fitted") == "1"; }, 10s, "the fit report"));
  EXPECT_EQ(calib_diag("fit_trials"), "7");
  EXPECT_EQ(calib_diag("fit_cycles_used"), std::to_string(ref_used));
  EXPECT_EQ(calib_diag("model_sha256"), msg.sha256());

  // (b) A mapper started now, after the model was published, gets it and maps trial 008 with it.
  const std::string trial_file = bandai(8);
  const Trial trial = as_received(io::load_trial(trial_file, io::LoadOptions{}));
  const auto model = std::make_shared<const Model>(published);
  const TrialRun reference = run_online(model, model->params.mode, trial);
  start("mapper", {bin + "/rehab-mapper", "--domain", dom});
  ASSERT_TRUE(wait_until([&] { return latest(diagnostics, "mapper")["model"].rfind("topic", 0) == 0; }, 30s,
                         "the late mapper taking the latched model"));
  Child& bridge = start("sensor_bridge_8",
                        {bin + "/rehab-sensor-bridge", "--domain", dom, "--file", trial_file, "--speed", "4",
                         "--param", "replay.min_subscribers=3"});  // test, calibration, mapper
  const std::size_t n = trial.size();
  ASSERT_TRUE(
      wait_until([&] { return setpoints.size() >= n; },
                 std::chrono::milliseconds(static_cast<long>(trial.duration_s() / 4.0 * 1000.0)) + 30s,
                 "one setpoint per arm sample from the late mapper"));
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(send("sensor_bridge", Cmd::SHUTDOWN));
  {
    const auto rc = bridge.wait_for_exit(15s);
    ASSERT_TRUE(rc.has_value()) << "sensor_bridge_8 did not exit\n" << logs();
    ASSERT_EQ(*rc, 0) << logs();
    children.forget_last();
  }
  const auto sp = setpoints.items();
  ASSERT_EQ(sp.size(), n);
  auto same = [](const JS& m, const LegSetpoint& r) {
    if (m.position().size() != (r.valid ? 2u : 0u)) return false;
    return !r.valid ||
           (m.position()[0] == deg_to_wire(r.hip_deg) && m.position()[1] == deg_to_wire(r.knee_deg));
  };
  std::size_t valid = 0, exact = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(parse_seq_frame_id(sp[i].header().frame_id()), i);
    const LegSetpoint& r = reference.setpoints[i];
    ASSERT_EQ(sp[i].position().size(), r.valid ? 2u : 0u) << "setpoint " << i;
    if (!r.valid) continue;
    ++valid;
    exact += same(sp[i], r);
  }
  EXPECT_GT(valid, n / 2);
  EXPECT_EQ(exact, valid);

  // A model received mid-run is taken at a cycle boundary only: replay 008 again (stamps start over: the
  // mapper resets) and publish a model (the same text, another session) a third of the way in. The setpoints
  // must equal run_online up to some closing sample c, and a fresh mapper fed from c + 1 on after it.
  Writer<rehab_msgs::msg::CalibrationModel, rehab_msgs::msg::CalibrationModelPubSubType> second(
      participant, topics::kCalibrationModel);
  Child& again =
      start("sensor_bridge_9", {bin + "/rehab-sensor-bridge", "--domain", dom, "--file", trial_file,
                                "--speed", "4", "--param", "replay.min_subscribers=3"});
  ASSERT_TRUE(
      wait_until([&] { return setpoints.size() >= n + n / 3; }, 60s, "the second replay's first third"));
  rehab_msgs::msg::CalibrationModel m2 = msg;
  m2.header().frame_id("session=test");
  ASSERT_TRUE(second.write(m2));
  ASSERT_TRUE(wait_until([&] { return setpoints.size() >= 2 * n; }, 60s, "the second replay"));
  ASSERT_TRUE(wait_until([&] { return latest(diagnostics, "mapper")["model_swaps"] == "1"; }, 10s,
                         "the mapper swapping models"));
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(send("", Cmd::SHUTDOWN));
  for (auto& c : children.all()) {
    const auto s = c->wait_for_exit(15s);
    ASSERT_TRUE(s.has_value()) << c->name() << " did not exit after SHUTDOWN\n" << logs();
    EXPECT_EQ(*s, 0) << c->name() << "\n" << logs();
  }
  (void)again;
  const auto all = setpoints.items();
  ASSERT_EQ(all.size(), 2 * n);
  std::vector<std::size_t> closings;
  {
    OnlineMapper om(model, model->params.mode);
    for (std::size_t i = 0; i < n; ++i)
      if (om.push({trial.time_s[i], trial.angle(Channel::kShoulder)[i], trial.angle(Channel::kElbow)[i]})
              .closed)
        closings.push_back(i);
  }
  // The second replay's stamps start over: the mapper resets, re-seeded with the first replay's last output
  // (the value the leg was left at), so its first curve blends from there.
  auto sample = [&](std::size_t i) {
    return ArmSample{trial.time_s[i], trial.angle(Channel::kShoulder)[i], trial.angle(Channel::kElbow)[i]};
  };
  std::optional<LegOutput> first_last;
  {
    OnlineMapper first(model, model->params.mode);
    for (std::size_t i = 0; i < n; ++i) first.push(sample(i));
    first_last = first.last_output();
  }
  std::vector<LegSetpoint> second_reference;
  {
    OnlineMapper second_run(model, model->params.mode);
    if (first_last) second_run.seed(*first_last);
    for (std::size_t i = 0; i < n; ++i) second_reference.push_back(second_run.push(sample(i)).setpoint);
  }
  std::optional<std::size_t> swap_at;
  for (std::size_t c : closings) {
    bool ok = true;
    for (std::size_t i = 0; i <= c && ok; ++i) ok = same(all[n + i], second_reference[i]);
    // The swapped-in mapper is seeded with the old one's last output (its first curve blends from there).
    OnlineMapper old(model, model->params.mode), fresh(model, model->params.mode);
    if (first_last) old.seed(*first_last);
    for (std::size_t i = 0; i <= c && ok; ++i)
      old.push({trial.time_s[i], trial.angle(Channel::kShoulder)[i], trial.angle(Channel::kElbow)[i]});
    if (old.last_output()) fresh.seed(*old.last_output());
    for (std::size_t i = c + 1; i < n && ok; ++i)
      ok = same(
          all[n + i],
          fresh.push({trial.time_s[i], trial.angle(Channel::kShoulder)[i], trial.angle(Channel::kElbow)[i]})
              .setpoint);
    if (ok) {
      swap_at = c;
      break;
    }
  }
  ASSERT_TRUE(swap_at.has_value()) << "the mid-run model was not taken exactly at a cycle boundary";
  EXPECT_GE(*swap_at, n / 3 - 1);

  std::cout << "calibration over DDS: " << total << " samples, 7 trials, " << ref_used << " cycles; |dT| "
            << dT << ", |db| " << db << "; late mapper: " << valid << " valid setpoints, " << exact
            << " bit-exact; mid-run model taken at the cycle closing at sample " << *swap_at << "\n";
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(DdsCalibration, SelfSessionFitsTheHealthyPairAndTheMapperSwapsToItAtACycleBoundary) {
  // 80-84, see harness.hpp (the tests of this file run one after the other).
  const int domain = 80 + static_cast<int>(getpid() % 5);
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_self_test_" + std::to_string(getpid()));
  fs::create_directories(dir);

  // The population model the mapper starts on (and the refused session's prior): walks 004-007.
  std::vector<Trial> population_trials;
  for (int i = 4; i <= 7; ++i) population_trials.push_back(as_received(io::load_trial(bandai(i), {})));
  const fs::path population_file = dir / "population.yaml";
  io::save_model(calibration::calibrate(population_trials, MethodParams{}).model, population_file.string());
  const auto population = std::make_shared<const Model>(io::load_model(population_file.string()));

  // The self session's reference: the healthy pair (left arm, right leg) of walks 001-003, as received.
  io::LoadOptions other;
  other.side = opposite(Side::kRightArmLeftLeg);
  std::vector<Trial> healthy_trials, driving_trials;
  for (int i = 1; i <= 3; ++i) {
    healthy_trials.push_back(as_received(io::load_trial(bandai(i), other)));
    driving_trials.push_back(as_received(io::load_trial(bandai(i), {})));
  }
  const calibration::Result ref = calibration::calibrate_mirrored(healthy_trials, MethodParams{});
  const calibration::SelfCrossValidation ref_cv =
      calibration::cross_validate_self(healthy_trials, MethodParams{}, MethodParams{}.mode);
  int ref_used = 0;
  for (const auto& t : ref.trials) ref_used += t.cycles_used;

  Observer rig(domain);
  auto &arm = rig.arm, &healthy = rig.healthy, &setpoints = rig.setpoints;
  auto& models = rig.models;
  auto& diagnostics = rig.diagnostics;
  auto& model_reader = rig.model_reader;
  auto& command = rig.command;

  const std::string bin = REHAB_BIN_DIR;
  const std::string dom = std::to_string(domain);
  const fs::path model_file = dir / "self.yaml";
  ChildSet children(dir, 200s);
  auto send = [&](const std::string& node, std::uint8_t id) { return rig.send(node, id); };
  auto calib_diag = [&](const std::string& key) { return latest(diagnostics, "calibration")[key]; };
  auto wait_until = [&](const std::function<bool()>& ready, std::chrono::milliseconds timeout,
                        const std::string& what) { return children.wait_until(ready, timeout, what); };
  auto fixed3 = [](double v) {  // as the quality report prints its figures
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    return std::string(buf);
  };
  // One bridge run of walk i with its healthy pair; waits until every sample arrived, then shuts it down.
  // Subscribers: the arm stream the test and the mapper (once started), the healthy pair the test and the
  // calibration component.
  std::size_t arm_expected = 0;
  auto replay_healthy = [&](ChildSet& set, int i, int arm_subscribers) {
    const std::string name = "sensor_bridge_self_" + std::to_string(i);
    Child& bridge = set.start(name, {bin + "/rehab-sensor-bridge", "--domain", dom, "--file", bandai(i),
                                     "--speed", "10", "--param", "replay.publish_healthy=true", "--param",
                                     "replay.min_subscribers=" + std::to_string(arm_subscribers), "--param",
                                     "replay.min_healthy_subscribers=2"});
    arm_expected += driving_trials[static_cast<std::size_t>(i - 1)].size();
    if (!set.wait_until([&] { return arm.size() >= arm_expected && healthy.size() >= arm_expected; }, 60s,
                        name + " replaying its trial"))
      return false;
    if (!send("sensor_bridge", Cmd::SHUTDOWN)) return false;
    const auto rc = bridge.wait_for_exit(15s);
    EXPECT_TRUE(rc.has_value() && *rc == 0) << name << "\n" << set.logs();
    set.forget_last();
    return rc.has_value() && *rc == 0;
  };

  // A session of too few cycles (two walks, about 12 cycles: enough to calibrate, fewer than self.min_cycles
  // 1000): the clear ERROR, no model.
  {
    Child& calib =
        children.start("calibration_short",
                       {bin + "/rehab-calibration", "--domain", dom, "--model",
                        (dir / "refused.yaml").string(), "--param", "session.kind=self", "--param",
                        "self.min_cycles=1000", "--param", "self.prior_file=" + population_file.string()});
    ASSERT_TRUE(wait_until([&] { return command.matched() >= 1 && model_reader.matched() >= 1; }, 30s,
                           "discovery of the calibration component"));
    ASSERT_TRUE(wait_until([&] { return calib_diag("session_kind") == "self"; }, 10s, "its diagnostics"));
    EXPECT_EQ(calib_diag("self_prior_file"), population_file.string());
    ASSERT_TRUE(send("calibration", Cmd::SESSION_START));
    ASSERT_TRUE(wait_until([&] { return calib_diag("session") == "collecting"; }, 10s, "session started"));
    ASSERT_TRUE(replay_healthy(children, 1, 1));
    ASSERT_TRUE(replay_healthy(children, 2, 1));
    ASSERT_TRUE(wait_until([&] { return calib_diag("healthy_samples") == std::to_string(arm_expected); }, 15s,
                           "the calibration component holding every healthy-pair sample"));
    ASSERT_TRUE(send("calibration", Cmd::SESSION_STOP));
    ASSERT_TRUE(wait_until([&] { return calib_diag("sessions_failed") == "1"; }, 60s, "the refusal"));
    std::uint8_t level = 0;
    const auto d = latest(diagnostics, "calibration", &level);
    EXPECT_EQ(level, 2);
    EXPECT_NE(d.at("__message").find("fewer than self.min_cycles = 1000"), std::string::npos)
        << d.at("__message");
    EXPECT_EQ(models.size(), 0u);
    EXPECT_FALSE(fs::exists(dir / "refused.yaml"));
    ASSERT_TRUE(send("calibration", Cmd::SHUTDOWN));
    const auto rc = calib.wait_for_exit(15s);
    ASSERT_TRUE(rc.has_value() && *rc == 0) << children.logs();
    children.forget_last();
  }

  // The mapper runs on the population model file; then the self session of walks 001-003.
  children.start("mapper", {bin + "/rehab-mapper", "--domain", dom, "--model", population_file.string()});
  ASSERT_TRUE(wait_until([&] { return latest(diagnostics, "mapper")["model"] == population_file.string(); },
                         30s, "the mapper on the population model"));
  children.start("calibration", {bin + "/rehab-calibration", "--domain", dom, "--model", model_file.string(),
                                 "--param", "session.kind=self", "--param", "self.min_cycles=10"});
  // Session 0: this component's own diagnostics, not the refused one's last.
  ASSERT_TRUE(
      wait_until([&] { return calib_diag("session_kind") == "self" && calib_diag("session_id") == "0"; }, 30s,
                 "the self calibration component"));
  ASSERT_TRUE(send("calibration", Cmd::SESSION_START));
  ASSERT_TRUE(wait_until([&] { return calib_diag("session") == "collecting"; }, 10s, "self session started"));
  const std::size_t history_start = arm_expected;  // the mapper hears the arm streams from here on
  for (int i = 1; i <= 3; ++i) ASSERT_TRUE(replay_healthy(children, i, 2));
  const std::size_t healthy_total = arm_expected - history_start;
  ASSERT_TRUE(wait_until([&] { return calib_diag("healthy_samples") == std::to_string(healthy_total); }, 15s,
                         "every healthy-pair sample of the self session"));
  EXPECT_EQ(calib_diag("session_trials"), "3");
  ASSERT_TRUE(send("calibration", Cmd::SESSION_STOP));
  ASSERT_TRUE(wait_until([&] { return models.size() >= 1; }, 90s, "the published self model"));
  const Model self = io::model_from_yaml(models.items().front().yaml(), "topic");
  ASSERT_TRUE(self.provenance.mirrored_from.has_value());
  EXPECT_EQ(*self.provenance.mirrored_from, Side::kLeftArmRightLeg);
  EXPECT_EQ(self.side, Side::kRightArmLeftLeg);
  EXPECT_FALSE(self.blend.has_value());
  ASSERT_EQ(self.provenance.inputs.size(), 3u);
  EXPECT_NE(self.provenance.inputs[0].path.find(topics::kHealthyJointStates.name), std::string::npos);
  ASSERT_EQ(self.map.T.rows(), ref.model.map.T.rows());
  ASSERT_EQ(self.map.T.cols(), ref.model.map.T.cols());
  EXPECT_LE((self.map.T - ref.model.map.T).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((self.map.b - ref.model.map.b).cwiseAbs().maxCoeff(), 1e-9);
  ASSERT_TRUE(wait_until([&] { return calib_diag("sessions_fitted") == "1"; }, 10s, "the quality report"));
  EXPECT_EQ(calib_diag("fit_cycles_used"), std::to_string(ref_used));
  EXPECT_EQ(calib_diag("self_mirrored_from"), "left-arm-right-leg");
  EXPECT_EQ(calib_diag("self_cv_folds"),
            "trials x3 (" + std::to_string(ref_cv.folds_unfitted) + " too small to calibrate)");
  const std::string hip = fixed3(ref_cv.hip_concurrent_rmse_deg),
                    knee = fixed3(ref_cv.knee_concurrent_rmse_deg);
  EXPECT_EQ(calib_diag("self_cv_hip_rmse_deg"), hip);
  EXPECT_EQ(calib_diag("self_cv_knee_rmse_deg"), knee);
  ASSERT_TRUE(
      wait_until([&] { return latest(diagnostics, "mapper")["model_pending"].rfind("topic", 0) == 0; }, 10s,
                 "the self model pending in the mapper (no cycle since it arrived)"));

  // Walk 008 (driving pair only): the mapper swaps population -> self at its first cycle boundary.
  const std::string trial_file = bandai(8);
  const Trial trial = as_received(io::load_trial(trial_file, io::LoadOptions{}));
  const std::size_t n = trial.size();
  Child& bridge = children.start(
      "sensor_bridge_8", {bin + "/rehab-sensor-bridge", "--domain", dom, "--file", trial_file, "--speed", "4",
                          "--param", "replay.min_subscribers=2"});  // test, mapper
  ASSERT_TRUE(wait_until([&] { return setpoints.size() >= healthy_total + n; }, 60s, "walk 008 mapped"));
  ASSERT_TRUE(wait_until([&] { return latest(diagnostics, "mapper")["model_swaps"] == "1"; }, 10s,
                         "the mapper swapping to the self model"));
  EXPECT_EQ(latest(diagnostics, "mapper")["model"].rfind("topic", 0), 0u);
  (void)bridge;
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(send("", Cmd::SHUTDOWN));
  for (auto& c : children.all()) {
    const auto st = c->wait_for_exit(15s);
    ASSERT_TRUE(st.has_value()) << c->name() << " did not exit after SHUTDOWN\n" << children.logs();
    EXPECT_EQ(*st, 0) << c->name() << "\n" << children.logs();
  }
  const auto all = setpoints.items();
  ASSERT_EQ(all.size(), healthy_total + n);

  // What the mapper did before: walks 001-003 on the population model, each restart re-seeded with the
  // last output (time went back), then walk 008 so started.
  auto sample = [](const Trial& t, std::size_t i) {
    return ArmSample{t.time_s[i], t.angle(Channel::kShoulder)[i], t.angle(Channel::kElbow)[i]};
  };
  std::optional<LegOutput> last;
  for (const Trial& t : driving_trials) {
    OnlineMapper m(population, population->params.mode);
    if (last) m.seed(*last);
    for (std::size_t i = 0; i < t.size(); ++i) m.push(sample(t, i));
    last = m.last_output();
  }
  auto same = [](const JS& m, const LegSetpoint& r) {
    if (m.position().size() != (r.valid ? 2u : 0u)) return false;
    return !r.valid ||
           (m.position()[0] == deg_to_wire(r.hip_deg) && m.position()[1] == deg_to_wire(r.knee_deg));
  };
  const auto self_model = std::make_shared<const Model>(self);
  std::optional<std::size_t> swap_at;
  OnlineMapper old(population, population->params.mode);
  if (last) old.seed(*last);
  for (std::size_t c = 0; c < n && !swap_at; ++c) {
    const MapperStep step = old.push(sample(trial, c));
    ASSERT_TRUE(same(all[healthy_total + c], step.setpoint)) << "walk 008 sample " << c << " before the swap";
    if (!step.closed) continue;
    // The first closing cycle: from the next sample on, the self model, seeded with the old one's output.
    OnlineMapper fresh(self_model, self_model->params.mode);
    if (old.last_output()) fresh.seed(*old.last_output());
    std::size_t valid_after = 0;
    for (std::size_t i = c + 1; i < n; ++i) {
      const LegSetpoint r = fresh.push(sample(trial, i)).setpoint;
      ASSERT_TRUE(same(all[healthy_total + i], r)) << "walk 008 sample " << i << " after the swap at " << c;
      valid_after += r.valid;
    }
    EXPECT_GT(valid_after, n / 3);
    swap_at = c;
  }
  ASSERT_TRUE(swap_at.has_value()) << "walk 008 closed no cycle";

  // A self session with the population prior (self.prior_file): the blend, as calibrate_blended makes it from
  // walks 001-003, with the weight and what each source scores on diagnostics.
  const calibration::Result ref_blend =
      calibration::calibrate_blended(healthy_trials, population, MethodParams{}, MethodParams{}.mode);
  ChildSet blend_children(dir, 120s);
  Child& blender = blend_children.start(
      "calibration_blend", {bin + "/rehab-calibration", "--domain", dom, "--model",
                            (dir / "blend.yaml").string(), "--param", "session.kind=self", "--param",
                            "self.min_cycles=10", "--param", "self.prior_file=" + population_file.string()});
  ASSERT_TRUE(blend_children.wait_until(
      [&] {
        return calib_diag("self_prior_file") == population_file.string() && calib_diag("session_id") == "0";
      },
      30s, "the blend calibration component"));
  ASSERT_TRUE(send("calibration", Cmd::SESSION_START));
  ASSERT_TRUE(blend_children.wait_until([&] { return calib_diag("session") == "collecting"; }, 10s,
                                        "blend session started"));
  for (int i = 1; i <= 3; ++i) ASSERT_TRUE(replay_healthy(blend_children, i, 1));
  ASSERT_TRUE(send("calibration", Cmd::SESSION_STOP));
  ASSERT_TRUE(blend_children.wait_until([&] { return calib_diag("sessions_fitted") == "1"; }, 90s,
                                        "the blend session's report"));
  ASSERT_TRUE(blend_children.wait_until([&] { return models.size() >= 2; }, 10s, "the published blend"));
  const Model blend = io::model_from_yaml(models.items().back().yaml(), "topic");
  ASSERT_TRUE(blend.blend.has_value());
  ASSERT_TRUE(blend.provenance.mirrored_from.has_value());
  EXPECT_EQ(blend.blend->self_weight, ref_blend.model.blend->self_weight);
  EXPECT_EQ(blend.blend->prior_path, population_file.string());
  EXPECT_EQ(blend.blend->prior_sha256, io::sha256_file(population_file.string()));
  EXPECT_LE((blend.map.T - ref_blend.model.map.T).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(calib_diag("blend_self_weight"), fixed3(ref_blend.model.blend->self_weight));
  EXPECT_EQ(calib_diag("blend_prior_weight"), fixed3(1.0 - ref_blend.model.blend->self_weight));
  EXPECT_EQ(calib_diag("blend_cv_self_deg"), fixed3(ref_blend.model.blend->cv_self_deg));
  EXPECT_EQ(calib_diag("blend_cv_prior_deg"), fixed3(ref_blend.model.blend->cv_prior_deg));
  EXPECT_EQ(calib_diag("blend_cv_blend_deg"), fixed3(ref_blend.model.blend->cv_blend_deg));
  ASSERT_TRUE(send("calibration", Cmd::SHUTDOWN));
  const auto blender_rc = blender.wait_for_exit(15s);
  ASSERT_TRUE(blender_rc.has_value() && *blender_rc == 0) << blend_children.logs();

  std::cout << "self session over DDS: " << healthy_total << " healthy-pair samples, 3 trials, " << ref_used
            << " cycles; held-out " << hip << " / " << knee
            << " deg hip / knee; the mapper took the self model at the cycle closing at sample " << *swap_at
            << " of walk 008; blend of walks 001-003: self weight " << blend.blend->self_weight << "\n";
  if (!HasFailure()) fs::remove_all(dir);
}

// Self-session parameters that cannot work are refused at start, naming the parameter: no component runs
// half-configured.
TEST(DdsCalibration, SelfSessionParametersThatCannotWorkAreRefusedAtStart) {
  const int domain = 80 + static_cast<int>(getpid() % 5);  // 80-84, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_self_params_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string bin = REHAB_BIN_DIR;
  const std::string dom = std::to_string(domain);
  const std::string model = (dir / "m.yaml").string();
  const struct {
    std::vector<std::string> args;
    std::string says;
  } cases[] = {
      {{bin + "/rehab-sensor-bridge", "--source", "udp", "--param", "replay.publish_healthy=true"},
       "replay.publish_healthy: the UDP sample datagram"},
      {{bin + "/rehab-calibration", "--model", model, "--param", "session.kind=mirror"},
       "'session.kind': 'mirror' is not population or self"},
      {{bin + "/rehab-calibration", "--model", model, "--param", "self.prior_file=" + model},
       "self.prior_file ('" + model + "') is set but session.kind is population"},
      {{bin + "/rehab-calibration", "--model", model, "--param", "session.kind=self", "--param",
        "self.prior_file=" + (dir / "missing.yaml").string()},
       "parameter self.prior_file: "},
  };
  int k = 0;
  for (const auto& c : cases) {
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"--domain", dom});
    Child child("refused_" + std::to_string(k), args, dir / ("refused_" + std::to_string(k) + ".log"));
    ++k;
    const auto rc = child.wait_for_exit(30s);
    ASSERT_TRUE(rc.has_value()) << c.args[0] << " did not exit\n" << child.log();
    EXPECT_NE(*rc, 0) << child.log();
    EXPECT_NE(child.log().find(c.says), std::string::npos) << child.log();
  }
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
