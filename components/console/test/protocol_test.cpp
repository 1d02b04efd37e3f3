// The console's wire formats (protocol.hpp) and status frame (status.hpp): pure functions, no sockets.
#include "rehab/console/protocol.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "rehab/components/messages.hpp"
#include "rehab/console/status.hpp"
#include "rehab_msgs/msg/LifecycleCommand.h"

namespace rehab::console {
namespace {

using nlohmann::json;
namespace Cmd = rehab_msgs::msg::LifecycleCommand_Constants;

TEST(ConsoleProtocol, SubprotocolIsTheFirstKnownOneOffered) {
  EXPECT_EQ(choose_subprotocol({"x", "foxglove.websocket.v1"}), Subprotocol::kFoxglove);
  EXPECT_EQ(choose_subprotocol({"rehab.console.v1", "foxglove.websocket.v1"}), Subprotocol::kPage);
  EXPECT_EQ(choose_subprotocol({}), std::nullopt);
  EXPECT_EQ(choose_subprotocol({"foxglove.websocket.v2"}), std::nullopt);
}

TEST(ConsoleProtocol, ServerInfoAndAdvertiseFollowTheFoxgloveSpec) {
  const json info = json::parse(foxglove_server_info("rehab-console", "s1"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "rehab-console");
  EXPECT_TRUE(info["capabilities"].is_array() && info["capabilities"].empty());
  EXPECT_EQ(info["supportedEncodings"], json::array({"cdr"}));
  EXPECT_EQ(info["sessionId"], "s1");

  const json adv = json::parse(
      foxglove_advertise({{3, "/rehab/arm/joint_states", "sensor_msgs/msg/JointState", "string[] name\n"}}));
  ASSERT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 1u);
  const json& c = adv["channels"][0];
  EXPECT_EQ(c["id"], 3);
  EXPECT_EQ(c["topic"], "/rehab/arm/joint_states");
  EXPECT_EQ(c["encoding"], "cdr");
  EXPECT_EQ(c["schemaName"], "sensor_msgs/msg/JointState");
  EXPECT_EQ(c["schemaEncoding"], "ros2msg");
  EXPECT_EQ(c["schema"], "string[] name\n");
}

TEST(ConsoleProtocol, MessageDataIsOpcodeSubscriptionTimestampPayloadLittleEndian) {
  const std::string m =
      foxglove_message_data(0x01020304u, 0x1122334455667788ull, {0x00, 0x01, 0x00, 0x00, 0xab});
  ASSERT_EQ(m.size(), 1u + 4u + 8u + 5u);
  const auto b = [&](std::size_t i) { return static_cast<unsigned char>(m[i]); };
  EXPECT_EQ(b(0), 0x01);
  EXPECT_EQ(b(1), 0x04);
  EXPECT_EQ(b(4), 0x01);
  EXPECT_EQ(b(5), 0x88);
  EXPECT_EQ(b(12), 0x11);
  EXPECT_EQ(b(13), 0x00);
  EXPECT_EQ(b(14), 0x01);
  EXPECT_EQ(b(17), 0xab);
}

TEST(ConsoleProtocol, SubscribeAndUnsubscribeParseAndBadOpsAreNamed) {
  const auto s = parse_foxglove_client_op(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":1},{"id":7,"channelId":3}]})");
  ASSERT_TRUE(std::holds_alternative<FoxgloveSubscribe>(s));
  const auto& subs = std::get<FoxgloveSubscribe>(s).subscriptions;
  ASSERT_EQ(subs.size(), 2u);
  EXPECT_EQ(subs[1], std::make_pair(7u, 3u));
  const auto u = parse_foxglove_client_op(R"({"op":"unsubscribe","subscriptionIds":[7]})");
  ASSERT_TRUE(std::holds_alternative<FoxgloveUnsubscribe>(u));
  EXPECT_EQ(std::get<FoxgloveUnsubscribe>(u).subscription_ids, std::vector<std::uint32_t>{7});

  const auto error = [](const std::string& text) {
    const auto op = parse_foxglove_client_op(text);
    return std::holds_alternative<ProtocolError>(op) ? std::get<ProtocolError>(op).message : "(parsed)";
  };
  EXPECT_NE(error("{not json").find("not a JSON object"), std::string::npos);
  EXPECT_NE(error(R"({"op":"publish"})").find("\"publish\" is not supported"), std::string::npos);
  EXPECT_NE(error(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})").find("uint32"),
            std::string::npos);
  EXPECT_NE(error(R"({"op":"subscribe","subscriptions":[{"id":1}]})").find("channelId"), std::string::npos);
  EXPECT_NE(error(R"({"op":"unsubscribe"})").find("subscriptionIds"), std::string::npos);
}

TEST(ConsoleProtocol, ThinningKeepsTheEndsEvenlySpacedAndSaysSo) {
  Series s;
  for (int i = 0; i < 101; ++i) s.push(i, 2.0 * i, -i);
  Series few = s;
  EXPECT_FALSE(thin(few, 200));
  EXPECT_EQ(few.size(), 101u);
  EXPECT_TRUE(thin(s, 11));
  ASSERT_EQ(s.size(), 11u);
  for (std::size_t k = 0; k < 11; ++k) {
    EXPECT_EQ(s.t[k], 10.0 * static_cast<double>(k));
    EXPECT_EQ(s.a[k], 2.0 * s.t[k]);
    EXPECT_EQ(s.b[k], -s.t[k]);
  }
  Series one = few;
  EXPECT_TRUE(thin(one, 1));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one.t[0], 100.0);  // the latest
}

TEST(ConsoleProtocol, FrameCarriesOnlyNewStreamsInDegreesWithNanAsNull) {
  PageFrame f;
  f.t = 1.5;
  f.arm = Series{};
  f.arm->push(0.01, 12.5, 30.0);
  f.setpoint = Series{};
  f.setpoint->push(0.01, std::nan(""), std::nan(""));
  f.actuator = Series{};  // nothing new: omitted
  const json j = json::parse(page_frame_json(f));
  EXPECT_EQ(j["op"], "frame");
  EXPECT_EQ(j["t"], 1.5);
  EXPECT_EQ(j["arm"]["shoulder"], json::array({12.5}));
  EXPECT_EQ(j["arm"]["elbow"], json::array({30.0}));
  EXPECT_TRUE(j["setpoint"]["hip"][0].is_null());
  EXPECT_TRUE(j["setpoint"]["knee"][0].is_null());
  EXPECT_FALSE(j.contains("actuator"));
  EXPECT_FALSE(j.contains("leg"));
  EXPECT_FALSE(j.contains("thinned"));
  f.thinned = true;
  EXPECT_EQ(json::parse(page_frame_json(f))["thinned"], true);
}

TEST(ConsoleProtocol, HelloReferenceAndResult) {
  const json h = json::parse(page_hello_json({"0.2.0", "console", 7, 30.0, true}));
  EXPECT_EQ(h, json::parse(R"({"op":"hello","version":"0.2.0","node":"console","domain":7,"page_rate_hz":30.0,
                               "control_requires_token":true})"));
  Reference r;
  r.cycle = 4;
  r.start_t = 2.0;
  r.t = {0.0, 0.5};
  r.hip = {10.0, 20.0};
  r.knee = {5.0, std::nan("")};
  const json ref = json::parse(page_reference_json(r));
  EXPECT_EQ(ref["op"], "reference");
  EXPECT_EQ(ref["cycle"], 4);
  EXPECT_EQ(ref["hip"], json::array({10.0, 20.0}));
  EXPECT_TRUE(ref["knee"][1].is_null());
  EXPECT_EQ(json::parse(page_result_json(3, true, "")), json::parse(R"({"op":"result","id":3,"ok":true})"));
  EXPECT_EQ(json::parse(page_result_json(4, false, "operator token refused"))["error"],
            "operator token refused");
}

TEST(ConsoleProtocol, PageCommandsParseAndMalformedOnesAreNamed) {
  const auto c = parse_page_command(R"({"op":"command","id":9,"action":"rearm","token":"abc"})");
  ASSERT_TRUE(std::holds_alternative<PageCommand>(c));
  EXPECT_EQ(std::get<PageCommand>(c).id, 9);
  EXPECT_EQ(std::get<PageCommand>(c).action, Action::kRearm);
  EXPECT_EQ(std::get<PageCommand>(c).token, "abc");
  const auto estop = parse_page_command(R"({"op":"command","id":1,"action":"estop"})");
  ASSERT_TRUE(std::holds_alternative<PageCommand>(estop));
  EXPECT_EQ(std::get<PageCommand>(estop).token, "");
  const auto lc = parse_page_command(
      R"({"op":"command","id":2,"action":"lifecycle","node":"mapper","transition":"deactivate","token":"t"})");
  ASSERT_TRUE(std::holds_alternative<PageCommand>(lc));
  EXPECT_EQ(std::get<PageCommand>(lc).node, "mapper");

  const auto error = [](const std::string& text) {
    const auto r = parse_page_command(text);
    return std::holds_alternative<PageCommandError>(r) ? std::get<PageCommandError>(r)
                                                       : PageCommandError{-1, ""};
  };
  EXPECT_EQ(error(R"({"op":"command","id":5,"action":"fly"})").id, 5);
  EXPECT_NE(error(R"({"op":"command","id":5,"action":"fly"})").message.find("'fly'"), std::string::npos);
  EXPECT_NE(
      error(R"({"op":"command","id":5,"action":"lifecycle","transition":"activate"})").message.find("node"),
      std::string::npos);
  EXPECT_NE(error(R"({"op":"command","action":"lifecycle","node":"mapper","transition":"shutdown"})")
                .message.find("'shutdown'"),
            std::string::npos);
  EXPECT_NE(error(R"({"op":"command","action":"rearm","token":5})").message.find("token"), std::string::npos);
  EXPECT_NE(error(R"({"op":"hello"})").message.find("\"hello\""), std::string::npos);
  EXPECT_NE(error("[1,2]").message.find("not a JSON object"), std::string::npos);
}

TEST(ConsoleProtocol, TokenRuleEstopAlwaysTheRestOnlyWithTheConfiguredToken) {
  PageCommand c;
  c.action = Action::kEstop;
  EXPECT_EQ(refusal_of(c, ""), "");
  EXPECT_EQ(refusal_of(c, "secret"), "");
  for (Action a : {Action::kRearm, Action::kSessionStart, Action::kSessionStop, Action::kLifecycle}) {
    c.action = a;
    c.token = "";
    EXPECT_EQ(refusal_of(c, "secret"), "operator token refused");
    c.token = "secreT";
    EXPECT_EQ(refusal_of(c, "secret"), "operator token refused");
    c.token = "secret";
    EXPECT_EQ(refusal_of(c, "secret"), "");
    EXPECT_EQ(refusal_of(c, ""), "no operator token configured");
  }
}

TEST(ConsoleProtocol, TokenMatchIsExactEquality) {
  EXPECT_TRUE(token_matches("a1b2", "a1b2"));
  EXPECT_FALSE(token_matches("a1b2", "a1b3"));
  EXPECT_FALSE(token_matches("a1b", "a1b2"));
  EXPECT_FALSE(token_matches("a1b2c", "a1b2"));
  EXPECT_FALSE(token_matches("", "a"));
  EXPECT_TRUE(token_matches("", ""));  // refusal_of never asks with an empty configured token
  EXPECT_FALSE(token_matches(std::string("a\0b", 3), "a"));
}

TEST(ConsoleProtocol, CommandsMapToTheLifecycleCommandsTheCliSends) {
  PageCommand c;
  c.action = Action::kEstop;
  EXPECT_EQ(lifecycle_command_of(c).transition, Cmd::ESTOP);
  EXPECT_EQ(lifecycle_command_of(c).node, "");  // every bridge, as `rehab estop`
  c.action = Action::kRearm;
  EXPECT_EQ(lifecycle_command_of(c).transition, Cmd::REARM);
  c.action = Action::kSessionStart;
  EXPECT_EQ(lifecycle_command_of(c).transition, Cmd::SESSION_START);
  EXPECT_EQ(lifecycle_command_of(c).node, "calibration");
  c.action = Action::kSessionStop;
  EXPECT_EQ(lifecycle_command_of(c).transition, Cmd::SESSION_STOP);
  c.action = Action::kLifecycle;
  c.node = "mapper";
  for (const auto& [name, id] :
       std::vector<std::pair<std::string, std::uint8_t>>{{"configure", Cmd::CONFIGURE},
                                                         {"activate", Cmd::ACTIVATE},
                                                         {"deactivate", Cmd::DEACTIVATE},
                                                         {"cleanup", Cmd::CLEANUP}}) {
    c.transition = name;
    EXPECT_EQ(lifecycle_command_of(c).transition, id) << name;
    EXPECT_EQ(lifecycle_command_of(c).node, "mapper");
  }
}

TEST(ConsoleProtocol, WebFilesArePlainNamesOfTheWebRootOnly) {
  EXPECT_EQ(web_file_of("/"), "index.html");
  EXPECT_EQ(web_file_of("/?x=1"), "index.html");
  EXPECT_EQ(web_file_of("/console.js"), "console.js");
  EXPECT_EQ(web_file_of("/console.css?v=2#top"), "console.css");
  EXPECT_EQ(web_file_of("/../etc/passwd"), std::nullopt);
  EXPECT_EQ(web_file_of("/.."), std::nullopt);
  EXPECT_EQ(web_file_of("/a..b"), std::nullopt);
  EXPECT_EQ(web_file_of("/.hidden"), std::nullopt);
  EXPECT_EQ(web_file_of("/img/x.png"), std::nullopt);
  EXPECT_EQ(web_file_of("/%2e%2e"), std::nullopt);
  EXPECT_EQ(web_file_of("/a\\b"), std::nullopt);
  EXPECT_EQ(web_file_of("console.js"), std::nullopt);
  EXPECT_EQ(content_type_of("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_of("console.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_of("console.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type_of("x.png"), "image/png");
  EXPECT_EQ(content_type_of("README"), "application/octet-stream");
}

TEST(ConsoleStatus, FieldsComeFromDiagnosticsSafetyAndModelAndNullWhenUnknown) {
  RigStatus s;
  json j = json::parse(status_json(s, 0.0, 0));
  EXPECT_TRUE(j["nodes"].empty());
  EXPECT_TRUE(j["mapper"].is_null());
  EXPECT_TRUE(j["actuator"].is_null());
  EXPECT_TRUE(j["calibration"].is_null());

  EXPECT_TRUE(s.take_diagnostics({"rehab/mapper",
                                  0,
                                  "active",
                                  "rig1",
                                  {{"state", "active"}, {"mode", "whole-cycle"}, {"cycles_accepted", "12"}}},
                                 1.0));
  EXPECT_FALSE(s.take_diagnostics({"rehab/mapper",
                                   0,
                                   "active",
                                   "rig1",
                                   {{"state", "active"}, {"mode", "whole-cycle"}, {"cycles_accepted", "13"}}},
                                  2.0));  // a counter is not a change of what the status shows at once
  EXPECT_TRUE(s.take_diagnostics({"rehab/mapper", 1, "active: warn", "rig1", {{"state", "active"}}}, 2.5));
  EXPECT_TRUE(s.take_diagnostics({"rehab/calibration",
                                  0,
                                  "active",
                                  "rig1",
                                  {{"state", "active"},
                                   {"session", "collecting"},
                                   {"session_trials", "2"},
                                   {"arm_samples", "1234"},
                                   {"fit_trials", "7"},
                                   {"fit_cycles_used", "40"}}},
                                 2.5));
  ActuatorReport a;
  a.state = "tracking";
  a.cause = "none";
  a.limited = {0, 1};
  EXPECT_TRUE(s.take_actuator(a));
  EXPECT_FALSE(s.take_actuator(a));
  a.estop_latched = true;
  EXPECT_TRUE(s.take_actuator(a));
  EXPECT_TRUE(s.take_model({"abc", "2026-12-17T00:00:00Z", {{"y1 hip trough", 0.5, 1.5}}}));

  j = json::parse(status_json(s, 3.0, 2));
  EXPECT_EQ(j["op"], "status");
  EXPECT_EQ(j["clients"], 2);
  ASSERT_EQ(j["nodes"].size(), 2u);
  EXPECT_EQ(j["nodes"][1]["name"], "mapper");
  EXPECT_EQ(j["nodes"][1]["level"], "WARN");
  EXPECT_EQ(j["nodes"][1]["host"], "rig1");
  EXPECT_DOUBLE_EQ(j["nodes"][1]["age_s"].get<double>(), 0.5);
  EXPECT_TRUE(j["mapper"]["mode"].is_null());  // the latest report had none
  EXPECT_TRUE(j["mapper"]["cycles_rejected"].is_null());
  EXPECT_EQ(j["actuator"]["state"], "tracking");
  EXPECT_EQ(j["actuator"]["estop_latched"], true);
  EXPECT_EQ(j["actuator"]["limited"], json::array({0, 1}));
  EXPECT_EQ(j["calibration"]["session"], "running");
  EXPECT_EQ(j["calibration"]["trials"], 2);           // so far, not the last fit's 7
  EXPECT_TRUE(j["calibration"]["cycles"].is_null());  // not known before the fit
  EXPECT_EQ(j["calibration"]["samples"], 1234);
  EXPECT_EQ(j["calibration"]["model"]["sha256"], "abc");
  EXPECT_EQ(j["calibration"]["model"]["table1"][0]["value"], 0.5);
  EXPECT_EQ(j["calibration"]["model"]["table1"][0]["std"], 1.5);
}

TEST(ConsoleStatus, CalibrationCountsAreTheSessionsWhileCollectingAndTheFitsAfter) {
  RigStatus s;
  const auto calibration = [&](const std::string& session) {
    s.take_diagnostics({"rehab/calibration",
                        0,
                        "active",
                        "rig1",
                        {{"state", "active"},
                         {"session", session},
                         {"session_trials", "1"},
                         {"arm_samples", "0"},
                         {"fit_trials", "3"},
                         {"fit_samples", "3000"},
                         {"fit_cycles_used", "25"}}},
                       1.0);
    return json::parse(status_json(s, 1.0, 0))["calibration"];
  };
  json c = calibration("idle");
  EXPECT_EQ(c["session"], "idle");
  EXPECT_EQ(c["trials"], 3);
  EXPECT_EQ(c["cycles"], 25);
  EXPECT_EQ(c["samples"], 3000);
  c = calibration("collecting");
  EXPECT_EQ(c["session"], "running");
  EXPECT_EQ(c["trials"], 1);
  EXPECT_TRUE(c["cycles"].is_null());
  EXPECT_EQ(c["samples"], 0);
}

TEST(ConsoleStatus, CountersAreNumbersWhenWholeAndNullOtherwise) {
  RigStatus s;
  s.take_diagnostics({"rehab/mapper",
                      0,
                      "",
                      "",
                      {{"cycles_accepted", "x1"}, {"cycles_rejected", "4"}, {"out_of_calibration", "-2"}}},
                     0.0);
  const json j = json::parse(status_json(s, 0.0, 0));
  EXPECT_TRUE(j["mapper"]["cycles_accepted"].is_null());
  EXPECT_EQ(j["mapper"]["cycles_rejected"], 4);
  EXPECT_TRUE(j["mapper"]["out_of_calibration"].is_null());
}

TEST(ConsoleStatus, InvalidUtf8FromTheRigDoesNotBreakTheFrame) {
  RigStatus s;
  s.take_diagnostics({"rehab/mapper", 0, std::string("bad \xff byte"), "h", {}}, 0.0);
  EXPECT_TRUE(json::accept(status_json(s, 0.0, 0)));
}

TEST(LifecycleCommandId, NamesOfTransitionsAndSessions) {
  EXPECT_EQ(components::lifecycle_command_id("configure"), Cmd::CONFIGURE);
  EXPECT_EQ(components::lifecycle_command_id("shutdown"), Cmd::SHUTDOWN);
  EXPECT_EQ(components::lifecycle_command_id("session_start"), Cmd::SESSION_START);
  EXPECT_EQ(components::lifecycle_command_id("session_stop"), Cmd::SESSION_STOP);
  EXPECT_EQ(components::lifecycle_command_id("estop"), std::nullopt);  // its own command, `rehab estop`
  EXPECT_EQ(components::lifecycle_command_id(""), std::nullopt);
}

}  // namespace
}  // namespace rehab::console
