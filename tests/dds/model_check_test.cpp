// The mapper's model plausibility check on the topic path (docs/SAFETY.md): a model from
// rt/rehab/calibration/model whose leg curves leave the actuator's position limits, in the mode the mapper
// plays, is rejected (models_rejected, diagnostics WARN naming the joint) and the model in use is kept; a
// plausible one is taken. Domain 97 (harness.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab_msgs/msg/CalibrationModelPubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;

rehab_msgs::msg::CalibrationModel message(const Model& m, const std::string& session) {
  rehab_msgs::msg::CalibrationModel msg;
  msg.header().frame_id("session=" + session);
  msg.format_version(static_cast<std::uint32_t>(Model::kFormatVersion));
  msg.yaml(io::model_to_yaml(m));
  msg.sha256(io::sha256_hex(msg.yaml()));
  return msg;
}

TEST(DdsModelCheck, AnImplausibleTopicModelIsRejectedAndTheCurrentOneKept) {
  const int domain = 97;
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_model_check_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::vector<Trial> trials;
  for (int i = 1; i <= 7; ++i) trials.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
  const Model good = calibration::calibrate(trials, MethodParams{}).model;
  Model bad = good;  // the default mode's own offset: the hip curve's mean raised by 100 deg
  bad.whole_cycle.output_mean[0] += 100.0;

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
  Collector<diagnostic_msgs::msg::DiagnosticArray> diagnostics;
  Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> diag_reader(
      participant, topics::kDiagnostics,
      [&](diagnostic_msgs::msg::DiagnosticArray&& m) { diagnostics.add(std::move(m)); });
  Writer<rehab_msgs::msg::CalibrationModel, rehab_msgs::msg::CalibrationModelPubSubType> models(
      participant, topics::kCalibrationModel);

  ChildSet children(dir, 60s);
  children.start("mapper", {std::string(REHAB_BIN_DIR) + "/rehab-mapper", "--domain", std::to_string(domain),
                            "--param", "diagnostics.period_s=0.2"});
  auto diag = [&](const std::string& key) { return latest(diagnostics, "mapper")[key]; };
  ASSERT_TRUE(children.wait_until([&] { return models.matched() >= 1 && diag("model") == "none"; }, 30s,
                                  "the mapper waiting for a model"));
  auto good_msg = message(good, "good"), bad_msg = message(bad, "bad");
  ASSERT_TRUE(models.write(good_msg));
  ASSERT_TRUE(children.wait_until([&] { return diag("model").rfind("topic session=good", 0) == 0; }, 20s,
                                  "the mapper taking the plausible model"));
  ASSERT_TRUE(models.write(bad_msg));
  ASSERT_TRUE(children.wait_until([&] { return diag("models_rejected") == "1"; }, 20s,
                                  "the mapper rejecting the implausible model"));
  std::uint8_t level = 0;
  const auto d = latest(diagnostics, "mapper", &level);
  EXPECT_EQ(d.at("models_received"), "2");
  EXPECT_EQ(d.at("model_pending"), "none");
  EXPECT_EQ(d.at("model").rfind("topic session=good", 0), 0u) << d.at("model");  // the current one kept
  const std::string why = d.at("__message");
  for (const char* part : {"session=bad", "refused", "in mode whole-cycle", "hip reaches",
                           "above its maximum", "joint_limits.yaml"})
    EXPECT_NE(why.find(part), std::string::npos) << part << " in: " << why;
  EXPECT_EQ(level, 1) << why;  // WARN
  children.all().front()->signal(SIGTERM);
  EXPECT_EQ(children.all().front()->wait_for_exit(15s), 0) << children.logs();
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
