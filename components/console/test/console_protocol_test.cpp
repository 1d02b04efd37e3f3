// rehab-console against a replayed session (label integration, DDS domain 75): the real actuator bridge,
// mapper and sensor bridge on loopback, the console on a free port of 127.0.0.1, and clients of both
// subprotocols made here with websocketpp.
//   - foxglove.websocket.v1: the arm and setpoint channels subscribed receive EVERY sample the rig published
//     (the seq=<n> of header.frame_id without a gap, as many as this test's own DDS readers got), decoded
//     with the ADVERTISED schema text by a generic ros2msg decoder (ros2msg_cdr.hpp) and equal to the typed
//     decode; then a clean close (1000).
//   - rehab.console.v1: hello, frames at about page_rate_hz in degrees, status; a missing or wrong token
//     refused (ok:false, stderr names the client and action, never a token); the E-stop without a token
//     latches the actuator (its own rt/rehab/actuator/safety); the re-arm with the token is taken.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "console_rig.hpp"
#include "rehab/bag/rig_bag.hpp"
#include "ros2msg_cdr.hpp"
#include "ws_client.hpp"

namespace rehab::console::test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;

constexpr int kDomain = 75;

std::uint32_t le32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}
std::uint64_t le64(const std::string& s, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}
std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

struct Received {
  std::uint64_t receive_ns;
  std::vector<std::uint8_t> cdr;
};

// The messageData frames of `fox`, by subscription id.
std::map<std::uint32_t, std::vector<Received>> message_data(TestWsClient& fox) {
  std::map<std::uint32_t, std::vector<Received>> out;
  for (const WsFrame& f : fox.frames()) {
    if (!f.binary) continue;
    EXPECT_GE(f.payload.size(), 13u + 4u);
    EXPECT_EQ(static_cast<unsigned char>(f.payload[0]), 0x01);
    out[le32(f.payload, 1)].push_back(
        {le64(f.payload, 5), std::vector<std::uint8_t>(f.payload.begin() + 13, f.payload.end())});
  }
  return out;
}

std::string seq_range(const std::vector<Received>& got) {
  if (got.empty()) return "none";
  const auto seq = [](const Received& r) {
    return std::to_string(
        parse_seq_frame_id(bag::from_cdr<JSP, JS>(r.cdr, "").header().frame_id()).value_or(~0ull));
  };
  return seq(got.front()) + ".." + seq(got.back());
}

TEST(ConsoleProtocol, ReplayedSessionEverySampleToFoxgloveFramesAndCommandsToThePage) {
  ConsoleRig rig(kDomain, "protocol");
  const std::uint64_t start_ns = wall_ns();
  const fs::path model = rig.model();
  rig.actuator();
  rig.mapper(model);
  const int port = rig.console();
  ASSERT_GT(port, 0);

  // ---- Foxglove: serverInfo, advertise, subscribe to the arm and the setpoints --------------------------
  TestWsClient fox(port, "foxglove.websocket.v1");
  ASSERT_TRUE(fox.wait_open(5s)) << rig.children().logs();
  EXPECT_EQ(fox.subprotocol(), "foxglove.websocket.v1");
  ASSERT_TRUE(rig.children().wait_until([&] { return fox.ops("advertise").size() == 1; }, 5s, "advertise"));
  const json info = fox.ops("serverInfo").at(0);
  EXPECT_EQ(info["supportedEncodings"], json::array({"cdr"}));
  std::map<std::string, json> channels;
  const json advertise = fox.ops("advertise").at(0);
  for (const json& c : advertise["channels"]) channels[c["topic"].get<std::string>()] = c;
  for (const RigTopic& t : rig_topics()) {
    const std::string ros = *ros_topic_name_of(t.spec->name);
    ASSERT_TRUE(channels.count(ros)) << ros << " not advertised";
    EXPECT_EQ(channels[ros]["schemaName"], t.ros_type);
    EXPECT_EQ(channels[ros]["encoding"], "cdr");
    EXPECT_EQ(channels[ros]["schemaEncoding"], "ros2msg");
    EXPECT_FALSE(channels[ros]["schema"].get<std::string>().empty());
  }
  const json& arm_channel = channels["/rehab/arm/joint_states"];
  const json& setpoint_channel = channels["/rehab/leg/setpoints"];
  fox.send(json{
      {"op", "subscribe"},
      {"subscriptions",
       {{{"id", 10}, {"channelId", arm_channel["id"]}}, {{"id", 11}, {"channelId", setpoint_channel["id"]}}}}}
               .dump());
  // A bad op is answered with a status, the connection stays.
  fox.send(R"({"op":"subscribe","subscriptions":[{"id":12,"channelId":999}]})");
  ASSERT_TRUE(
      rig.children().wait_until([&] { return !fox.ops("status").empty(); }, 5s, "status for channel 999"));
  EXPECT_NE(fox.ops("status")[0]["message"].get<std::string>().find("999"), std::string::npos);

  // ---- The page: hello ---------------------------------------------------------------------------------
  TestWsClient page(port, "rehab.console.v1");
  ASSERT_TRUE(page.wait_open(5s));
  ASSERT_TRUE(rig.children().wait_until([&] { return !page.ops("hello").empty(); }, 5s, "hello"));
  const json hello = page.ops("hello")[0];
  EXPECT_EQ(hello["node"], "console");
  EXPECT_EQ(hello["domain"], kDomain);
  EXPECT_EQ(hello["page_rate_hz"], 30.0);
  EXPECT_EQ(hello["control_requires_token"], true);

  // Readers of the arm: the mapper, the console, this test, and the gate the test opens once the console has
  // matched the arm writer. The subscription above is in place (its status answer came after it).
  rig.sensor(4);
  rig.release_sensor();
  ASSERT_TRUE(rig.wait_tracking(100));

  // ---- Page frames: about 30 per second, angles in degrees ----------------------------------------------
  const std::size_t frames_before = page.ops("frame").size();
  std::this_thread::sleep_for(3s);
  const std::size_t frames_in_3s = page.ops("frame").size() - frames_before;
  std::printf("[ figures  ] page frames: %.1f per second (page_rate_hz 30)\n",
              static_cast<double>(frames_in_3s) / 3.0);
  EXPECT_GE(frames_in_3s, 60u);   // 20/s: the machine is shared; the console asks for 30
  EXPECT_LE(frames_in_3s, 100u);  // never more than asked (plus a tick of slack)
  {
    std::map<std::uint64_t, JS> by_stamp;  // the arm as this test's DDS reader got it, by stamp (ns)
    for (const JS& m : rig.arm())
      by_stamp[static_cast<std::uint64_t>(m.header().stamp().sec()) * 1000000000ull +
               m.header().stamp().nanosec()] = m;
    std::size_t compared = 0;
    std::map<std::string, std::size_t> streams;  // frames carrying each other stream
    for (const json& f : page.ops("frame")) {
      for (const char* key : {"setpoint", "actuator", "leg"})
        if (f.contains(key)) ++streams[key];
      if (!f.contains("arm")) continue;
      for (std::size_t i = 0; i < f["arm"]["t"].size(); ++i) {
        const auto ns = static_cast<std::uint64_t>(std::llround(f["arm"]["t"][i].get<double>() * 1e9));
        const auto it = by_stamp.find(ns);
        if (it == by_stamp.end()) continue;
        EXPECT_EQ(f["arm"]["shoulder"][i].get<double>(), wire_to_deg(it->second.position()[0]));
        EXPECT_EQ(f["arm"]["elbow"][i].get<double>(), wire_to_deg(it->second.position()[1]));
        ++compared;
      }
    }
    EXPECT_GT(compared, 100u) << "frames' arm samples matched to the DDS samples by stamp";
    for (const char* key : {"setpoint", "actuator", "leg"}) EXPECT_GT(streams[key], 30u) << key;
  }
  ASSERT_FALSE(page.ops("status").empty());
  EXPECT_EQ(page.ops("status").back()["actuator"]["state"], "tracking");
  {  // the mapper's counters, from its diagnostics: numbers, not the null of a key it does not publish
    const json mapper = page.ops("status").back()["mapper"];
    for (const char* key : {"cycles_accepted", "cycles_rejected", "out_of_calibration"})
      EXPECT_TRUE(mapper[key].is_number_integer()) << key << ": " << mapper.dump();
  }

  // ---- Commands: the token rule --------------------------------------------------------------------------
  page.send(R"({"op":"command","id":1,"action":"rearm"})");
  page.send(R"({"op":"command","id":2,"action":"session_start","token":"wrong-token-4711"})");
  page.send(
      R"({"op":"command","id":3,"action":"lifecycle","node":"mapper","transition":"deactivate","token":"x"})");
  ASSERT_TRUE(rig.children().wait_until([&] { return page.ops("result").size() >= 3; }, 5s, "three results"));
  for (const json& r : page.ops("result")) {
    EXPECT_EQ(r["ok"], false) << r.dump();
    EXPECT_EQ(r["error"], "operator token refused") << r.dump();
  }
  const std::string console_log = rig.console_child()->log();
  EXPECT_NE(console_log.find("refused rearm from client"), std::string::npos) << console_log;
  EXPECT_NE(console_log.find("refused session_start from client"), std::string::npos) << console_log;
  EXPECT_NE(console_log.find("refused lifecycle mapper deactivate from client"), std::string::npos)
      << console_log;
  EXPECT_NE(console_log.find("127.0.0.1"), std::string::npos) << "the client's address is named";
  EXPECT_EQ(console_log.find("wrong-token-4711"), std::string::npos) << "a token was logged";
  EXPECT_EQ(console_log.find(kToken), std::string::npos) << "the token was logged";
  EXPECT_EQ(rig.diagnostics_of("mapper")["state"], "active");  // nothing was sent

  // The E-stop needs no token, and latches the actuator: its own message says so.
  const StallProbe probe;  // a stop after the re-arm is the test's failure unless the machine stalled
  const std::uint64_t estops_before = rig.safety().latest()->estop_commands();
  page.send(R"({"op":"command","id":4,"action":"estop"})");
  ASSERT_TRUE(rig.children().wait_until(
      [&] {
        const auto l = rig.safety().latest();
        return l && l->estop_latched() && l->estop_commands() > estops_before;
      },
      5s, "the E-stop latched by the actuator bridge"));
  ASSERT_TRUE(rig.children().wait_until([&] { return page.ops("result").size() >= 4; }, 5s, "E-stop result"));
  EXPECT_EQ(page.ops("result")[3], json::parse(R"({"op":"result","id":4,"ok":true})"));
  ASSERT_TRUE(rig.children().wait_until(
      [&] {
        const auto s = page.ops("status");
        return !s.empty() && s.back()["actuator"]["estop_latched"] == true;
      },
      5s, "the page's status showing the latch"));

  // At standstill, as the page shows it to the operator: a re-arm while still stopping is refused, rightly
  // (seen once in a loaded clone run, where the re-arm came before the leg had stopped).
  ASSERT_TRUE(rig.children().wait_until(
      [&] {
        const auto l = rig.safety().latest();
        return l && l->state() == SC::STOPPED;
      },
      5s, "the leg at standstill after the E-stop"));
  // The re-arm with the token is sent; the bridge's own checks release the latch (setpoints flow).
  page.send(json{{"op", "command"}, {"id", 5}, {"action", "rearm"}, {"token", kToken}}.dump());
  ASSERT_TRUE(rig.children().wait_until(
      [&] {
        const auto l = rig.safety().latest();
        return l && !l->estop_latched() && l->last_rearm_accepted();
      },
      10s, "the re-arm taken by the actuator bridge"));
  ASSERT_TRUE(rig.children().wait_until([&] { return page.ops("result").size() >= 5; }, 5s, "re-arm result"));
  EXPECT_EQ(page.ops("result")[4]["ok"], true);
  // Tracking again, unless the machine stalled (a stream stop the stall probe explains): then re-armed.
  const std::uint64_t stops_after_rearm = rig.safety().latest()->stops();
  rig.children().wait_until(
      [&] { return rig.safety().tracked_for(50) || rig.safety().latest()->stops() > stops_after_rearm; }, 10s,
      "tracking again");
  expect_tracked_all_along(rig, probe, stops_after_rearm, 50);

  // ---- Every sample to the Foxglove client ----------------------------------------------------------------
  std::this_thread::sleep_for(2s);
  rig.children().all()[3]->signal(SIGINT);  // the sensor bridge: the streams end
  ASSERT_EQ(rig.children().all()[3]->name(), "sensor_bridge");
  ASSERT_TRUE(rig.children().all()[3]->wait_for_exit(10s));
  rig.children().forget_last();
  std::this_thread::sleep_for(1s);  // the mapper's last setpoints
  const std::vector<JS> dds_arm = rig.arm();
  const std::vector<JS> dds_setpoints = rig.setpoints();
  ASSERT_GT(dds_arm.size(), 500u);
  ASSERT_TRUE(rig.children().wait_until(
      [&] {
        const auto data = message_data(fox);
        return data.count(10) && data.count(11) && data.at(10).size() >= dds_arm.size() &&
               data.at(11).size() >= dds_setpoints.size();
      },
      20s, "every arm and setpoint sample over Foxglove"))
      << "foxglove arm " << (message_data(fox).count(10) ? message_data(fox).at(10).size() : 0) << " of "
      << dds_arm.size() << ", setpoints "
      << (message_data(fox).count(11) ? message_data(fox).at(11).size() : 0) << " of " << dds_setpoints.size()
      << " (arm seq " << seq_range(message_data(fox)[10]) << " of " << seqs_of(dds_arm).front() << ".."
      << seqs_of(dds_arm).back() << "); console frames_dropped "
      << rig.diagnostics_of("console")["frames_dropped"];
  const auto data = message_data(fox);
  EXPECT_EQ(data.count(12), 0u);  // the refused subscription got nothing

  const Ros2MsgSchema arm_schema =
      Ros2MsgSchema::parse(arm_channel["schemaName"], arm_channel["schema"].get<std::string>());
  const Ros2MsgSchema setpoint_schema =
      Ros2MsgSchema::parse(setpoint_channel["schemaName"], setpoint_channel["schema"].get<std::string>());
  const std::uint64_t end_ns = wall_ns();
  const auto check_stream = [&](const std::vector<Received>& got, const std::vector<JS>& dds,
                                const Ros2MsgSchema& schema, const std::string& what) {
    // The console got every sample from seq 0 on; this test's reader may have matched a little later.
    ASSERT_GE(got.size(), dds.size()) << what;
    const std::size_t skip = got.size() - dds.size();
    std::vector<std::uint64_t> seqs;
    std::uint64_t last_ns = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      const MsgValue v = schema.decode(got[i].cdr);  // generic, from the advertised text
      const JS typed = bag::from_cdr<JSP, JS>(got[i].cdr, what);
      EXPECT_EQ(v.field("header").field("frame_id").text(), typed.header().frame_id());
      EXPECT_EQ(v.field("header").field("stamp").field("sec").number(), typed.header().stamp().sec());
      EXPECT_EQ(v.field("header").field("stamp").field("nanosec").number(), typed.header().stamp().nanosec());
      EXPECT_EQ(v.field("name").texts(), typed.name());
      EXPECT_EQ(v.field("position").numbers(), typed.position());
      EXPECT_EQ(v.field("velocity").numbers(), typed.velocity());
      // ... and what the rig published, sample for sample.
      if (i >= skip) {
        EXPECT_EQ(typed.header().frame_id(), dds[i - skip].header().frame_id()) << what << " " << i;
        EXPECT_EQ(typed.position(), dds[i - skip].position()) << what << " " << i;
      }
      // The replay's end_of_stream (messages.hpp) goes to Foxglove as it is, after the last sample: no seq.
      if (typed.header().frame_id() != components::kEndOfStreamFrameId)
        seqs.push_back(parse_seq_frame_id(typed.header().frame_id()).value_or(~0ull));
      EXPECT_GE(got[i].receive_ns, start_ns);
      EXPECT_LE(got[i].receive_ns, end_ns);
      EXPECT_GE(got[i].receive_ns + 50000000ull, last_ns) << "receive times go back more than 50 ms";
      last_ns = std::max(last_ns, got[i].receive_ns);
      if (HasFailure()) return;
    }
    EXPECT_EQ(seq_problems(seqs), "") << what << ": gaps or repeats in seq";
    EXPECT_EQ(seqs.front(), 0u) << what << ": the first sample";
  };
  check_stream(data.at(10), dds_arm, arm_schema, "arm");
  check_stream(data.at(11), dds_setpoints, setpoint_schema, "setpoints");
  std::printf("[ figures  ] foxglove: %zu arm and %zu setpoint samples, every one, no seq gap\n",
              data.at(10).size(), data.at(11).size());

  // ---- Clean close; HTTP ----------------------------------------------------------------------------------
  fox.close();
  ASSERT_TRUE(fox.wait_closed(5s));
  EXPECT_EQ(fox.close_code(), 1000);
  page.close();
  ASSERT_TRUE(page.wait_closed(5s));
  EXPECT_EQ(page.close_code(), 1000);
  EXPECT_TRUE(rig.children().wait_until([&] { return rig.diagnostics_of("console")["clients"] == "0"; }, 5s,
                                        "the console counting no client"));
  EXPECT_EQ(rig.diagnostics_of("console")["commands_accepted"], "2");
  EXPECT_EQ(rig.diagnostics_of("console")["commands_refused"], "3");

  rig.console_child()->signal(SIGTERM);
  EXPECT_EQ(rig.console_child()->wait_for_exit(10s), 0) << rig.console_child()->log();
}

// A client that offers neither subprotocol is refused at the handshake; the console stays up for others.
TEST(ConsoleProtocol, UnknownSubprotocolIsRefused) {
  ConsoleRig rig(kDomain, "subprotocol", std::chrono::seconds(60));
  const int port = rig.console();
  ASSERT_GT(port, 0);
  {
    TestWsClient other(port, "graphql-ws");
    EXPECT_FALSE(other.wait_open(2s));
  }
  StalledClient raw(port, "graphql-ws", {});
  EXPECT_NE(raw.status_line().find("400"), std::string::npos) << raw.status_line();
  TestWsClient page(port, "rehab.console.v1");
  EXPECT_TRUE(page.wait_open(5s));
  rig.console_child()->signal(SIGTERM);
  EXPECT_EQ(rig.console_child()->wait_for_exit(10s), 0);
}

}  // namespace
}  // namespace rehab::console::test
