// rehab-console under DDS-Security (label security, DDS domain 78): keys made with `rehab keys`, the sensor
// bridge and the console run with --secure, the console as its own identity `console`; a Foxglove client
// receives the arm stream from it, decoded with the advertised schema, without a seq gap.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "console_rig.hpp"
#include "ros2msg_cdr.hpp"
#include "ws_client.hpp"

namespace rehab::console::test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

TEST(ConsoleSecurity, TheConsoleRunsAsItsOwnIdentityAndSeesTheArmStream) {
  ConsoleRig rig(78, "secure");
  const std::string keys = (rig.dir() / "keys").string();
  const auto rehab = [&](const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), kBin + "/rehab");
    Child c(name, args, rig.dir() / (name + ".log"));
    EXPECT_EQ(c.wait_for_exit(60s), 0) << c.log();
  };
  rehab("keys_init", {"keys", "init", keys});
  for (const std::string id : {"sensor_bridge", "console"})
    rehab("keys_issue_" + id, {"keys", "issue", keys, id});
  ASSERT_FALSE(HasFailure());

  const int port = rig.console("console", {"--secure", keys});
  ASSERT_GT(port, 0);
  EXPECT_NE(rig.console_child()->log().find("secure as console"), std::string::npos)
      << rig.console_child()->log();
  TestWsClient fox(port, "foxglove.websocket.v1");
  ASSERT_TRUE(fox.wait_open(5s));
  ASSERT_TRUE(rig.children().wait_until([&] { return !fox.ops("advertise").empty(); }, 5s, "advertise"));
  fox.send(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
  rig.children().start("sensor_bridge",
                       {kBin + "/rehab-sensor-bridge", "--domain", rig.dom(), "--secure", keys, "--file",
                        bandai(8), "--loop", "--param", "replay.min_subscribers=1"});
  const auto binary = [&] {
    std::vector<std::vector<std::uint8_t>> out;
    for (const WsFrame& f : fox.frames())
      if (f.binary) out.emplace_back(f.payload.begin() + 13, f.payload.end());
    return out;
  };
  ASSERT_TRUE(rig.children().wait_until([&] { return binary().size() >= 200; }, 60s,
                                        "200 arm samples via the console"));
  const json advertise = fox.ops("advertise").at(0);
  const json& arm = advertise["channels"][0];
  ASSERT_EQ(arm["topic"], "/rehab/arm/joint_states");
  const Ros2MsgSchema schema = Ros2MsgSchema::parse(arm["schemaName"], arm["schema"].get<std::string>());
  std::vector<std::uint64_t> seqs;
  for (const auto& cdr : binary()) {
    const MsgValue v = schema.decode(cdr);
    EXPECT_EQ(v.field("position").list().size(), 2u);
    seqs.push_back(parse_seq_frame_id(v.field("header").field("frame_id").text()).value_or(~0ull));
  }
  EXPECT_EQ(seq_problems(seqs), "");
  std::printf("[ figures  ] secure console: %zu arm samples, seq %llu..%llu\n", seqs.size(),
              static_cast<unsigned long long>(seqs.front()), static_cast<unsigned long long>(seqs.back()));
  fox.close();
  EXPECT_TRUE(fox.wait_closed(5s));
}

}  // namespace
}  // namespace rehab::console::test
