// A calibration session over DDS, then a late-joining mapper:
//   (a) seven sensor-bridge runs (Bandai normal walks 001-007, arm and leg streams) into rehab-calibration
//       between SESSION_START and SESSION_STOP; the published model's T and b equal
//       rehab::calibration::calibrate on the same trials (loaded as the bridge loads them); an empty session
//       fails with an ERROR on diagnostics and publishes nothing;
//   (b) a mapper started after the model was published gets it (transient local) and its setpoints on trial
//       008 equal rehab::run_online with that model, bit for bit; a model published while it maps a second
//       replay is taken exactly at a cycle boundary (the mapper is rebuilt there).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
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

TEST(DdsCalibration, SessionPublishesCalibrateModelAndLateMapperUsesIt) {
  // 210-220, see harness.hpp.
  const int domain = 80 + static_cast<int>(getpid() % 10);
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

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  using JS = sensor_msgs::msg::JointState;
  using JSP = sensor_msgs::msg::JointStatePubSubType;
  Collector<JS> arm, leg, setpoints;
  Collector<rehab_msgs::msg::CalibrationModel> models;
  Collector<diagnostic_msgs::msg::DiagnosticArray> diagnostics;
  Reader<JS, JSP> arm_reader(participant, topics::kArmJointStates, [&](JS&& m) { arm.add(std::move(m)); });
  Reader<JS, JSP> leg_reader(participant, topics::kLegJointStates, [&](JS&& m) { leg.add(std::move(m)); });
  Reader<JS, JSP> sp_reader(participant, topics::kLegSetpoints, [&](JS&& m) { setpoints.add(std::move(m)); });
  Reader<rehab_msgs::msg::CalibrationModel, rehab_msgs::msg::CalibrationModelPubSubType> model_reader(
      participant, topics::kCalibrationModel,
      [&](rehab_msgs::msg::CalibrationModel&& m) { models.add(std::move(m)); });
  Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> diag_reader(
      participant, topics::kDiagnostics,
      [&](diagnostic_msgs::msg::DiagnosticArray&& m) { diagnostics.add(std::move(m)); });
  Writer<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType> command(
      participant, topics::kLifecycleCommand);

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
  auto send = [&](const std::string& node, std::uint8_t id) {
    rehab_msgs::msg::LifecycleCommand c;
    c.node(node);
    c.transition(id);
    return command.write(c);
  };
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

}  // namespace
}  // namespace rehab::components
