// Faults of the console (label fault, DDS domain 76): the console is never in the safety path.
//   - kill -9 of the console mid-session, with a page and a Foxglove client on it: the actuator keeps
//     tracking (no stop, no E-stop), the setpoints go on without a gap;
//   - a client that never reads (a raw socket that subscribes to every channel, then stalls): the rig loses
//     nothing (the mapper's sequence audit, this test's seq audit of the setpoints), another page client
//     keeps getting frames, the console's frames_dropped rises on its diagnostics and its RSS stays bounded.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "console_rig.hpp"
#include "ws_client.hpp"

namespace rehab::console::test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;

constexpr int kDomain = 76;

// Resident set size of `pid` in kB (/proc/PID/status VmRSS); 0 when unreadable.
std::uint64_t rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::strtoull(line.c_str() + 6, nullptr, 10);
  return 0;
}

std::uint64_t as_count(const std::map<std::string, std::string>& values, const std::string& key) {
  const auto it = values.find(key);
  return it == values.end() ? 0 : std::strtoull(it->second.c_str(), nullptr, 10);
}

TEST(ConsoleFault, KillNineOfTheConsoleMidSessionChangesNothingForTheRig) {
  ConsoleRig rig(kDomain, "kill");
  const fs::path model = rig.model();
  rig.actuator();
  rig.mapper(model);
  const int port = rig.console();
  ASSERT_GT(port, 0);
  TestWsClient page(port, "rehab.console.v1");
  TestWsClient fox(port, "foxglove.websocket.v1");
  ASSERT_TRUE(page.wait_open(5s) && fox.wait_open(5s));
  ASSERT_TRUE(rig.children().wait_until([&] { return !fox.ops("advertise").empty(); }, 5s, "advertise"));
  fox.send(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":2,"channelId":3}]})");
  rig.sensor(4);
  rig.release_sensor();
  ASSERT_TRUE(rig.wait_tracking(150));
  ASSERT_TRUE(rig.children().wait_until([&] { return page.ops("frame").size() > 10; }, 5s, "page frames"));

  const Safety before = *rig.safety().latest();
  const std::size_t setpoints_before = rig.setpoint_count();
  Child& console = *rig.console_child();
  console.signal(SIGKILL);
  ASSERT_EQ(console.wait_for_exit(5s), 128 + SIGKILL);
  // The console is gone for good: no longer a reason for the rig's waits to fail.
  auto& all = rig.children().all();
  all.erase(std::find_if(all.begin(), all.end(), [&](const auto& c) { return c.get() == &console; }));
  EXPECT_TRUE(page.wait_closed(5s) || page.failed());

  std::this_thread::sleep_for(3s);
  const Safety after = *rig.safety().latest();
  EXPECT_EQ(after.state(), SC::TRACKING)
      << after.state_name() << " " << after.cause_name() << ": " << after.detail();
  EXPECT_EQ(after.stops(), before.stops()) << "a stop after the console was killed: " << after.detail();
  EXPECT_FALSE(after.estop_latched());
  EXPECT_EQ(after.estop_commands(), before.estop_commands());
  EXPECT_TRUE(rig.safety().tracked_for(250)) << "tracking through the 3 s after the kill";
  const std::size_t setpoints_after = rig.setpoint_count();
  std::printf(
      "[ figures  ] after kill -9 of the console: %zu setpoints in 3 s, state %s, stops %llu -> %llu\n",
      setpoints_after - setpoints_before, after.state_name().c_str(),
      static_cast<unsigned long long>(before.stops()), static_cast<unsigned long long>(after.stops()));
  EXPECT_GE(setpoints_after - setpoints_before, 250u);  // 100 Hz for 3 s
  EXPECT_EQ(seq_problems(seqs_of(rig.setpoints())), "");
}

TEST(ConsoleFault, AClientThatNeverReadsCostsTheRigNothing) {
  ConsoleRig rig(kDomain, "stalled");
  const fs::path model = rig.model();
  rig.actuator();
  rig.mapper(model);
  const int port =
      rig.console("console", {"--param", "client_queue_frames=32", "--param", "client_buffer_bytes=16384"});
  ASSERT_GT(port, 0);
  const pid_t console_pid = rig.console_child()->pid();

  // Every channel, from a socket that reads nothing after the handshake; a page client that does read.
  json subs = json::array();
  for (std::uint32_t id = 1; id <= rig_topics().size(); ++id) subs.push_back({{"id", id}, {"channelId", id}});
  StalledClient stalled(port, "foxglove.websocket.v1",
                        {json{{"op", "subscribe"}, {"subscriptions", subs}}.dump()});
  ASSERT_NE(stalled.status_line().find("101"), std::string::npos) << stalled.status_line();
  StalledClient stalled_page(port, "rehab.console.v1", {});
  TestWsClient page(port, "rehab.console.v1");
  ASSERT_TRUE(page.wait_open(5s));

  rig.sensor(4);
  rig.release_sensor();
  ASSERT_TRUE(rig.wait_tracking(100));
  ASSERT_TRUE(
      rig.children().wait_until([&] { return as_count(rig.diagnostics_of("console"), "frames_dropped") > 0; },
                                30s, "frames dropped for the stalled clients"));
  const std::uint64_t rss_early = rss_kb(console_pid);
  const std::uint64_t dropped_early = as_count(rig.diagnostics_of("console"), "frames_dropped");
  const std::size_t page_frames_early = page.ops("frame").size();
  std::this_thread::sleep_for(8s);
  const std::uint64_t rss_late = rss_kb(console_pid);
  const auto console_diag = rig.diagnostics_of("console");
  const std::uint64_t dropped_late = as_count(console_diag, "frames_dropped");
  const auto frames = page.ops("frame");
  const std::size_t page_frames = frames.size() - page_frames_early;
  std::size_t arm_in_window = 0;  // arm samples the reading page got in the window: the streams reach it
  for (std::size_t i = page_frames_early; i < frames.size(); ++i)
    if (frames[i].contains("arm")) arm_in_window += frames[i]["arm"]["t"].size();
  std::printf("[ figures  ] the reading page got %zu arm samples in the 8 s window\n", arm_in_window);
  EXPECT_GE(arm_in_window, 600u) << "the console stopped passing samples while clients stalled";
  std::printf(
      "[ figures  ] stalled clients: frames_dropped %llu -> %llu in 8 s; console RSS %llu -> %llu kB; the "
      "reading page got %zu frames in 8 s; clients %s\n",
      static_cast<unsigned long long>(dropped_early), static_cast<unsigned long long>(dropped_late),
      static_cast<unsigned long long>(rss_early), static_cast<unsigned long long>(rss_late), page_frames,
      console_diag.count("clients") ? console_diag.at("clients").c_str() : "?");
  EXPECT_GT(dropped_late, dropped_early) << "the stalled clients' oldest frames keep being dropped";
  EXPECT_GE(page_frames, 8u * 15u) << "the page that reads keeps getting frames (about 30/s)";
  EXPECT_LT(rss_late, rss_early + 16 * 1024) << "the console's memory grows with a stalled client";
  EXPECT_EQ(console_diag.at("__message").find("frames dropped") != std::string::npos, true);

  // The rig lost nothing: the mapper's audit of the arm stream, this test's of the setpoints, the actuator.
  const auto mapper = rig.diagnostics_of("mapper");
  EXPECT_EQ(as_count(mapper, "arm_samples_lost"), 0u);
  EXPECT_EQ(as_count(mapper, "arm_sequence_gaps"), 0u);
  EXPECT_GT(as_count(mapper, "arm_samples"), 800u);
  EXPECT_EQ(seq_problems(seqs_of(rig.setpoints())), "");
  EXPECT_EQ(seq_problems(seqs_of(rig.arm())), "");
  EXPECT_TRUE(rig.safety().tracked_for(500))
      << "the actuator tracked all along: " << rig.safety().latest()->detail();

  rig.console_child()->signal(SIGTERM);
  EXPECT_EQ(rig.console_child()->wait_for_exit(10s), 0) << "a stalled client must not hold up the shutdown";
}

}  // namespace
}  // namespace rehab::console::test
