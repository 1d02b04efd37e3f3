// Faults of the console (label fault, DDS domain 76): the console is never in the safety path.
//   - kill -9 of the console mid-session, with a page and a Foxglove client on it: the actuator keeps
//     tracking (no stop, no E-stop), the setpoints go on without a gap;
//   - a client that never reads (a raw socket that subscribes to every channel, then stalls): the rig loses
//     nothing (the mapper's sequence audit, this test's seq audit of the setpoints), another page client
//     keeps getting frames, the console's frames_dropped rises on its diagnostics and its RSS and CPU time
//     stay bounded.
// In both, a stop of the actuator is the test's failure unless a real-time probe above the rig's priority saw
// the machine itself stall just before it (stall_probe.hpp: CI's virtual machines do, for 10-35 ms), and the
// rig then tracks again once re-armed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "console_rig.hpp"
#include "stall_probe.hpp"
#include "ws_client.hpp"

namespace rehab::console::test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr int kDomain = 76;

// Resident set size of `pid` in kB (/proc/PID/status VmRSS); 0 when unreadable.
std::uint64_t rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::strtoull(line.c_str() + 6, nullptr, 10);
  return 0;
}

// CPU time of `pid` so far (user + system, /proc/PID/stat), in seconds; 0 when unreadable.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t comm_end = stat.rfind(')');
  if (comm_end == std::string::npos) return 0;
  std::istringstream fields(stat.substr(comm_end + 2));  // from field 3, the state
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14) utime = std::strtoull(field.c_str(), nullptr, 10);
    if (i == 15) stime = std::strtoull(field.c_str(), nullptr, 10);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

#if defined(__SANITIZE_ADDRESS__)  // g++
#define REHAB_TEST_UNDER_ASAN 1
#elif defined(__has_feature)  // clang
#if __has_feature(address_sanitizer)
#define REHAB_TEST_UNDER_ASAN 1
#endif
#endif
#ifndef REHAB_TEST_UNDER_ASAN
#define REHAB_TEST_UNDER_ASAN 0
#endif

// While it lives, the processes this test starts run without ASan's quarantine (ASAN_OPTIONS, which
// children inherit); nothing in a build without AddressSanitizer.
class QuarantineOffForChildren final {
 public:
  QuarantineOffForChildren() {
#if REHAB_TEST_UNDER_ASAN
    const char* old = std::getenv("ASAN_OPTIONS");
    had_ = old != nullptr;
    if (had_) old_ = old;
    const std::string options = (had_ && !old_.empty() ? old_ + ":" : std::string()) + "quarantine_size_mb=0";
    setenv("ASAN_OPTIONS", options.c_str(), 1);
    active_ = true;
#endif
  }
  ~QuarantineOffForChildren() {
    if (!active_) return;
    if (had_)
      setenv("ASAN_OPTIONS", old_.c_str(), 1);
    else
      unsetenv("ASAN_OPTIONS");
  }
  QuarantineOffForChildren(const QuarantineOffForChildren&) = delete;
  QuarantineOffForChildren& operator=(const QuarantineOffForChildren&) = delete;

 private:
  bool active_ = false, had_ = false;
  std::string old_;
};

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
  const StallProbe probe;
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
  EXPECT_FALSE(after.estop_latched());
  EXPECT_EQ(after.estop_commands(), before.estop_commands());
  const std::size_t setpoints_after = rig.setpoint_count();
  expect_tracked_all_along(rig, probe, before.stops(), 250);  // through the 3 s after the kill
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
  int port = 0;
  {
    // Under AddressSanitizer the console's RSS is mostly ASan's quarantine (freed blocks held back, up to
    // 256 MB, to catch a use after free), which the frames dropped for the stalled clients fill: this one
    // console runs without it, so that the bound below is the console's memory. Every other console test
    // keeps the quarantine.
    const QuarantineOffForChildren no_quarantine;
    port =
        rig.console("console", {"--param", "client_queue_frames=32", "--param", "client_buffer_bytes=16384"});
  }
  ASSERT_GT(port, 0);
  const pid_t console_pid = rig.console_child()->pid();
  const StallProbe probe;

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
  const std::uint64_t stops_before = rig.safety().latest()->stops();
  // The stalled sockets are full once frames are dropped at the streams' rate (the page's 30 frames/s alone
  // is 60 in 2 s), not once: a hiccup of the console's server thread overflows a 32-frame queue in a burst
  // long before the kernel's socket buffers are full, and the window below would then see no drop at all.
  std::uint64_t dropped_from = 0;
  auto from = std::chrono::steady_clock::now();
  ASSERT_TRUE(rig.children().wait_until(
      [&] {
        const std::uint64_t dropped = as_count(rig.diagnostics_of("console"), "frames_dropped");
        if (std::chrono::steady_clock::now() - from < 2s) return false;
        const bool steady = dropped >= dropped_from + 40;
        dropped_from = dropped;
        from = std::chrono::steady_clock::now();
        return steady;
      },
      60s, "frames dropped at the streams' rate for the stalled clients"));
  const std::uint64_t rss_early = rss_kb(console_pid);
  const std::uint64_t dropped_early = as_count(rig.diagnostics_of("console"), "frames_dropped");
  const std::size_t page_frames_early = page.ops("frame").size();
  const double cpu_early = cpu_seconds(console_pid);
  std::this_thread::sleep_for(8s);
  const double console_cpu = (cpu_seconds(console_pid) - cpu_early) / 8.0;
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
      "reading page got %zu frames in 8 s; clients %s; console CPU %.1f %% of a core\n",
      static_cast<unsigned long long>(dropped_early), static_cast<unsigned long long>(dropped_late),
      static_cast<unsigned long long>(rss_early), static_cast<unsigned long long>(rss_late), page_frames,
      console_diag.count("clients") ? console_diag.at("clients").c_str() : "?", 100.0 * console_cpu);
  EXPECT_GT(dropped_late, dropped_early) << "the stalled clients' oldest frames keep being dropped";
  EXPECT_GE(page_frames, 8u * 15u) << "the page that reads keeps getting frames (about 30/s)";
  EXPECT_LT(rss_late, rss_early + 16 * 1024) << "the console's memory grows with a stalled client";
  EXPECT_LT(console_cpu, 0.25) << "a stalled client makes the console spin";
  EXPECT_EQ(console_diag.at("__message").find("frames dropped") != std::string::npos, true);

  // The rig lost nothing: the mapper's audit of the arm stream, this test's of the setpoints, the actuator.
  const auto mapper = rig.diagnostics_of("mapper");
  EXPECT_EQ(as_count(mapper, "arm_samples_lost"), 0u);
  EXPECT_EQ(as_count(mapper, "arm_sequence_gaps"), 0u);
  EXPECT_GT(as_count(mapper, "arm_samples"), 800u);
  EXPECT_EQ(seq_problems(seqs_of(rig.setpoints())), "");
  EXPECT_EQ(seq_problems(seqs_of(rig.arm())), "");
  expect_tracked_all_along(rig, probe, stops_before, 500);

  rig.console_child()->signal(SIGTERM);
  EXPECT_EQ(rig.console_child()->wait_for_exit(10s), 0) << "a stalled client must not hold up the shutdown";
}

}  // namespace
}  // namespace rehab::console::test
