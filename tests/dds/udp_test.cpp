// The UDP edges of the rig with the real programs on loopback (docs/UDP.md), domains 50-69:
//   (1) a motion-capture computer's stream: this test sends every sample of a bundled trial (arm and leg) as
//       sensor datagrams to rehab-sensor-bridge (source.kind=udp, port 0: the bridge says which on
//       diagnostics) with bad datagrams mixed in; every trial sample arrives on rt/rehab/arm|leg/joint_states
//       once, in order, seq contiguous, same values and stamps; each bad datagram is counted under its reason
//       and none is published (a NaN value travels as NaN, an out-of-range one as NaN: gaps, as in replay);
//   (2) a real drive: rehab-actuator-bridge (backend=udp) gets setpoints from this test's writer and sends
//       drive datagrams to a socket the test listens on: the command equals the setpoints, is limited in
//       position and velocity when they ask for more, and carries HOLD within the timeout after they stop.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/udp_datagram.hpp"
#include "rehab/components/udp_socket.hpp"
#include "rehab/io/load.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;
using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;
using Diag = diagnostic_msgs::msg::DiagnosticArray;
using DiagP = diagnostic_msgs::msg::DiagnosticArrayPubSubType;

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Bit-equal, NaN equal to any NaN.
bool same_value(double a, double b) { return (std::isnan(a) && std::isnan(b)) || bits(a) == bits(b); }

// Waits for `ready`, failing early when the child exits.
bool wait_until(Child& child, const std::function<bool()>& ready, std::chrono::milliseconds timeout,
                const char* what) {
  const auto end = SteadyClock::now() + timeout;
  while (SteadyClock::now() < end) {
    if (ready()) return true;
    if (auto s = child.poll()) {
      ADD_FAILURE() << child.name() << " exited with " << *s << " while waiting for " << what << "\n"
                    << child.log();
      return false;
    }
    std::this_thread::sleep_for(10ms);
  }
  ADD_FAILURE() << "timed out waiting for " << what << "\n" << child.log();
  return false;
}

TEST(DdsUdp, SensorBridgePublishesEveryValidDatagramAndCountsTheBadOnes) {
  const int domain = 50 + static_cast<int>(getpid() % 10);  // 50-59, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_udp_sensor_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const Trial trial = io::load_trial(bandai(8), io::LoadOptions{});
  const std::size_t n = trial.size();
  ASSERT_GT(n, 700u);
  // The trial itself is inside the bridge's default plausible ranges: the one out-of-range value counted
  // below is the injected one. Its own NaNs (if any) are counted as missing values.
  const double lo[] = {-180.0, -90.0, -90.0, -90.0}, hi[] = {180.0, 180.0, 150.0, 180.0};
  std::uint64_t trial_nans = 0;
  for (std::size_t c = 0; c < kChannelCount; ++c)
    for (double v : trial.angles_deg[c]) {
      if (std::isnan(v))
        ++trial_nans;
      else
        ASSERT_TRUE(v >= lo[c] && v <= hi[c]) << kChannelNames[c] << " " << v;
    }

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", "rehab/test");
  Collector<JS> arm, leg;
  Collector<Diag> diagnostics;
  Reader<JS, JSP> arm_reader(participant, topics::kArmJointStates, [&](JS&& m) { arm.add(std::move(m)); });
  Reader<JS, JSP> leg_reader(participant, topics::kLegJointStates, [&](JS&& m) { leg.add(std::move(m)); });
  Reader<Diag, DiagP> diag_reader(participant, topics::kDiagnostics,
                                  [&](Diag&& m) { diagnostics.add(std::move(m)); });

  Watchdog watchdog(120s);
  Child bridge("sensor_bridge",
               {std::string(REHAB_BIN_DIR) + "/rehab-sensor-bridge", "--domain", std::to_string(domain),
                "--source", "udp", "--param", "udp.port=0", "--param", "replay.publish_leg=true", "--param",
                "diagnostics.period_s=0.2"},
               dir / "sensor_bridge.log");
  watchdog.watch(bridge.pid());
  auto diag = [&](const std::string& key) { return latest(diagnostics, "sensor_bridge")[key]; };
  ASSERT_TRUE(wait_until(
      bridge,
      [&] { return arm_reader.matched() >= 1 && leg_reader.matched() >= 1 && diag("udp_port") != ""; }, 30s,
      "the bridge's writers and its UDP port"));
  const int port = std::stoi(diag("udp_port"));
  ASSERT_GT(port, 0);
  UdpSocket mocap = UdpSocket::sender("127.0.0.1", static_cast<std::uint16_t>(port));

  // The trial as the mocap computer sends it: its own seq from 1000, its clock in ns, arm and leg.
  udp::SensorDatagram d;
  d.stream_id = 4242;
  d.has_leg = true;
  std::uint64_t seq = 1000;
  auto datagram_of = [&](std::size_t i) {
    d.seq = seq++;
    d.time_ns = std::llround(trial.time_s[i] * 1e9);
    d.arm_deg = {trial.angle(Channel::kShoulder)[i], trial.angle(Channel::kElbow)[i]};
    d.leg_deg = {trial.angle(Channel::kHip)[i], trial.angle(Channel::kKnee)[i]};
    return d;
  };
  std::vector<std::array<double, 4>> expected(n);  // what the bridge must publish per trial sample
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 0; c < kChannelCount; ++c) expected[i][c] = trial.angles_deg[c][i];
  std::mt19937 rng(7);
  std::size_t sent = 0;
  auto send = [&](const std::vector<std::uint8_t>& b) {
    ASSERT_TRUE(mocap.send(b));
    ++sent;
  };
  std::vector<std::uint8_t> previous;
  const auto t_send = SteadyClock::now();
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 100) {
      std::vector<std::uint8_t> garbage(48);
      for (auto& x : garbage) x = static_cast<std::uint8_t>(rng() % 256);
      garbage[0] = 'X';
      send(garbage);                     // bad_magic
      send({'R', 'H', 'U', 'D', 1, 1});  // too_short
      auto v = udp::encode(datagram_of(i));
      --seq;
      v[4] = 9;
      send(v);  // bad_version
      v = udp::encode(datagram_of(i));
      --seq;
      v.push_back(0);
      send(v);  // bad_length
    }
    if (i == 200) send(previous);  // duplicate of sample 199
    if (i == 300) {                // time going back (seq moves on)
      udp::SensorDatagram back = datagram_of(i);
      back.time_ns = std::llround(trial.time_s[i - 5] * 1e9);
      back.arm_deg = {1.0, 2.0};
      send(udp::encode(back));
    }
    if (i == 400) {  // out of order: an old seq
      udp::SensorDatagram old = datagram_of(i);
      --seq;
      old.seq -= 50;
      send(udp::encode(old));
    }
    if (i == 500) seq += 3;  // the source lost three datagrams
    udp::SensorDatagram s = datagram_of(i);
    if (i == 600) {
      s.arm_deg[0] = std::nan("");  // a NaN travels as NaN
      expected[i][0] = std::nan("");
    }
    if (i == 700) {
      s.arm_deg[1] = 999.0;  // out of range: published as NaN
      expected[i][1] = std::nan("");
    }
    previous = udp::encode(s);
    send(previous);
    // About x4 real time, paced by the trial clock.
    std::this_thread::sleep_until(t_send +
                                  std::chrono::microseconds(static_cast<long>(trial.time_s[i] / 4.0 * 1e6)));
    if (HasFatalFailure()) return;
  }
  ASSERT_TRUE(wait_until(
      bridge,
      [&] {
        return arm.size() >= n && leg.size() >= n && diag("datagrams_received") == std::to_string(sent);
      },
      30s, "every trial sample on both streams and every datagram counted"));
  std::this_thread::sleep_for(300ms);  // anything extra would arrive now (and fail the counts below)
  bridge.signal(SIGINT);
  const auto rc = bridge.wait_for_exit(15s);
  ASSERT_TRUE(rc.has_value()) << "sensor bridge did not exit on SIGINT\n" << bridge.log();
  EXPECT_EQ(*rc, 0) << bridge.log();

  const auto arm_msgs = arm.items();
  const auto leg_msgs = leg.items();
  ASSERT_EQ(arm_msgs.size(), n);
  ASSERT_EQ(leg_msgs.size(), n);
  const std::vector<std::string> arm_names = {"right_shoulder_flexion", "right_elbow_flexion"};
  const std::vector<std::string> leg_names = {"left_hip_flexion", "left_knee_flexion"};
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto* m : {&arm_msgs[i], &leg_msgs[i]}) {
      ASSERT_EQ(parse_seq_frame_id(m->header().frame_id()), i) << "sample " << i;
      ASSERT_EQ(to_seconds(m->header().stamp()), trial.time_s[i]) << "sample " << i;
      ASSERT_EQ(m->position().size(), 2u);
    }
    ASSERT_EQ(arm_msgs[i].name(), arm_names);
    ASSERT_EQ(leg_msgs[i].name(), leg_names);
    for (std::size_t c = 0; c < 2; ++c) {
      ASSERT_TRUE(same_value(arm_msgs[i].position()[c], expected[i][c]))
          << "arm sample " << i << " " << kChannelNames[c] << ": " << arm_msgs[i].position()[c];
      ASSERT_TRUE(same_value(leg_msgs[i].position()[c], expected[i][2 + c]))
          << "leg sample " << i << " " << kChannelNames[2 + c] << ": " << leg_msgs[i].position()[c];
    }
  }
  std::uint8_t level = 0;
  auto counts = latest(diagnostics, "sensor_bridge", &level);
  const std::map<std::string, std::string> want = {
      {"source", "udp"},
      {"samples_published", std::to_string(n)},
      {"samples_accepted", std::to_string(n)},
      {"datagrams_received", std::to_string(n + 7)},
      {"datagrams_malformed", "4"},
      {"malformed_bad_magic", "1"},
      {"malformed_too_short", "1"},
      {"malformed_bad_version", "1"},
      {"malformed_bad_length", "1"},
      {"malformed_bad_kind", "0"},
      {"samples_duplicate", "1"},
      {"samples_time_not_increasing", "1"},
      {"samples_out_of_order", "1"},
      {"source_sequence_gaps", "1"},
      {"source_samples_missing", "3"},
      {"missing_values", std::to_string(trial_nans + 1)},
      {"values_out_of_range", "1"},
      {"source_restarts", "0"},
      {"bad_stamps", "0"},
      {"write_failures", "0"},
  };
  for (const auto& [k, v] : want) EXPECT_EQ(counts[k], v) << k << "\n" << bridge.log();
  EXPECT_EQ(level, 1) << counts["__message"];  // WARN: samples refused
  EXPECT_EQ(sent, n + 7);                      // 4 malformed, a duplicate, a time going back, an out-of-order
  std::cout << "sent " << sent << " datagrams (" << n << " trial samples), published " << arm_msgs.size()
            << " arm and leg samples\n";
  if (!HasFailure()) fs::remove_all(dir);
}

// What the test's drive socket received, with the arrival time.
struct DriveLog final {
  struct Entry {
    udp::DriveDatagram d;
    SteadyClock::time_point at;
  };
  std::mutex mutex;
  std::vector<Entry> entries;
  std::uint64_t malformed = 0;
  std::vector<Entry> items() {
    std::lock_guard<std::mutex> lock(mutex);
    return entries;
  }
  std::uint64_t malformed_count() {
    std::lock_guard<std::mutex> lock(mutex);
    return malformed;
  }
};

TEST(DdsUdp, ActuatorBridgeSendsTheLimitedCommandAndHoldsWhenSetpointsStop) {
  const int domain = 60 + static_cast<int>(getpid() % 10);  // 60-69, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_udp_drive_" + std::to_string(getpid()));
  fs::create_directories(dir);

  // The drive: a socket on an ephemeral loopback port, read by a thread until the test ends.
  UdpSocket drive = UdpSocket::bind("127.0.0.1", 0, 0.05);
  DriveLog log;
  std::atomic<bool> stop{false};
  std::thread receiver([&] {
    std::vector<std::uint8_t> b;
    while (!stop) {
      if (!drive.receive(b)) continue;
      const auto d = udp::decode_drive(b.data(), b.size());
      std::lock_guard<std::mutex> lock(log.mutex);
      if (d)
        log.entries.push_back({d.datagram, SteadyClock::now()});
      else
        ++log.malformed;
    }
  });
  struct Join {
    std::atomic<bool>& stop;
    std::thread& t;
    ~Join() {
      stop = true;
      t.join();
    }
  } join{stop, receiver};

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", "rehab/test");
  Collector<JS> states;
  Reader<JS, JSP> state_reader(participant, topics::kActuatorJointStates,
                               [&](JS&& m) { states.add(std::move(m)); });
  Writer<JS, JSP> setpoints(participant, topics::kLegSetpoints);

  const double timeout_s = 0.2, hip_vmax = 50.0, rate_hz = 100.0;
  Watchdog watchdog(120s);
  Child bridge("actuator_bridge",
               {std::string(REHAB_BIN_DIR) + "/rehab-actuator-bridge", "--domain", std::to_string(domain),
                "--param", "backend=udp", "--param", "udp.drive_address=127.0.0.1", "--param",
                "udp.drive_port=" + std::to_string(drive.local_port()), "--param",
                "limits.hip.max_velocity_deg_s=50", "--param", "setpoint_timeout_s=0.2"},
               dir / "actuator_bridge.log");
  watchdog.watch(bridge.pid());
  ASSERT_TRUE(wait_until(
      bridge, [&] { return setpoints.matched() >= 1 && state_reader.matched() >= 1 && !log.items().empty(); },
      30s, "the bridge's setpoint reader and its first drive datagrams"));
  EXPECT_EQ(log.items().front().d.flags, udp::kHoldFlag);  // no setpoint yet: hold

  auto write = [&](double hip, double knee) {
    JS m;
    m.name({"left_hip_flexion", "left_knee_flexion"});
    m.position({hip, knee});
    ASSERT_TRUE(setpoints.write(m));
  };
  // The bridge's reader may match this writer a little after the writer matched it: 0.5 s of the ramp's
  // first setpoint (where the drive is) before the ramp, so that the ramp itself is not cut.
  for (int k = 0; k < 50; ++k) {
    write(0.0, 0.0);
    std::this_thread::sleep_for(10ms);
  }
  // (a) a ramp within every limit (10 and 20 deg/s), starting where the drive is: sent exactly.
  const auto t_a = SteadyClock::now();
  std::vector<std::array<double, 2>> ramp;
  for (int k = 0; k < 150; ++k) {
    ramp.push_back({0.1 * k, 0.2 * k});
    write(ramp.back()[0], ramp.back()[1]);
    std::this_thread::sleep_for(10ms);
  }
  // (b) beyond the position limits (hip 60, knee 80): the command slews there at 50 deg/s and stops at them.
  const auto t_b = SteadyClock::now();
  for (int k = 0; k < 150; ++k) {
    write(100.0, 200.0);
    std::this_thread::sleep_for(10ms);
  }
  // (b2) empty setpoints ("no setpoint yet"): HOLD at once, though setpoints keep coming (no timeout);
  // then the limit setpoint again: the hold ends.
  const auto t_empty = SteadyClock::now();
  for (int k = 0; k < 30; ++k) {
    JS empty;
    empty.name({"left_hip_flexion", "left_knee_flexion"});
    ASSERT_TRUE(setpoints.write(empty));
    std::this_thread::sleep_for(10ms);
  }
  const auto t_resume = SteadyClock::now();
  for (int k = 0; k < 30; ++k) {
    write(100.0, 200.0);
    std::this_thread::sleep_for(10ms);
  }
  // (c) setpoints stop: HOLD within the timeout.
  const auto t_c = SteadyClock::now();
  ASSERT_TRUE(wait_until(
      bridge,
      [&] {
        for (const auto& e : log.items())
          if (e.at > t_c && (e.d.flags & udp::kHoldFlag)) return true;
        return false;
      },
      10s, "a HOLD datagram after the setpoints stopped"));
  std::this_thread::sleep_for(300ms);
  bridge.signal(SIGTERM);
  const auto rc = bridge.wait_for_exit(15s);
  ASSERT_TRUE(rc.has_value()) << "actuator bridge did not exit on SIGTERM\n" << bridge.log();
  EXPECT_EQ(*rc, 0) << bridge.log();
  std::this_thread::sleep_for(100ms);

  const auto all = log.items();
  EXPECT_EQ(log.malformed_count(), 0u);
  ASSERT_GT(all.size(), 300u);
  std::size_t in_a = 0, ramp_index = 0, in_b = 0, held_empty = 0, moving_empty = 0, resumed = 0;
  std::optional<SteadyClock::duration> hold_after;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const udp::DriveDatagram& d = all[i].d;
    ASSERT_EQ(d.seq, i) << "the drive got every datagram, in order";
    ASSERT_EQ(d.stream_id, all[0].d.stream_id);
    ASSERT_EQ(d.flags & udp::kStopFlag, 0);
    // Position and velocity limits on every command.
    EXPECT_GE(d.position_deg[0], -30.0);
    EXPECT_LE(d.position_deg[0], 60.0);
    EXPECT_GE(d.position_deg[1], -5.0);
    EXPECT_LE(d.position_deg[1], 80.0);
    EXPECT_LE(std::abs(d.velocity_deg_s[0]), hip_vmax * (1 + 1e-9)) << i;
    EXPECT_LE(std::abs(d.velocity_deg_s[1]), 600.0 * (1 + 1e-9)) << i;
    if (i > 0) {
      EXPECT_LE(std::abs(d.position_deg[0] - all[i - 1].d.position_deg[0]), hip_vmax / rate_hz + 1e-9) << i;
      EXPECT_EQ(d.time_ns - all[i - 1].d.time_ns, 10000000) << "control period";
    }
    const bool hold = (d.flags & udp::kHoldFlag) != 0;
    if (hold) {
      EXPECT_EQ(d.velocity_deg_s[0], 0.0);
      EXPECT_EQ(d.velocity_deg_s[1], 0.0);
      if (i > 0 && (all[i - 1].d.flags & udp::kHoldFlag)) {
        EXPECT_EQ(d.position_deg, all[i - 1].d.position_deg) << "a hold does not move";
      }
    }
    if (all[i].at > t_a + 50ms && all[i].at < t_b && !hold) {
      // (a): each command is one of the ramp's setpoints, bit for bit, in order.
      std::size_t k = ramp_index;
      while (k < ramp.size() && !(ramp[k][0] == d.position_deg[0] && ramp[k][1] == d.position_deg[1])) ++k;
      ASSERT_LT(k, ramp.size()) << "command " << d.position_deg[0] << ", " << d.position_deg[1]
                                << " is not a ramp setpoint at or after #" << ramp_index;
      ramp_index = k;
      ++in_a;
    }
    if (all[i].at > t_b && all[i].at < t_empty) ++in_b;
    if (all[i].at > t_empty + 100ms && all[i].at < t_resume) (hold ? held_empty : moving_empty)++;
    if (all[i].at > t_resume + 100ms && all[i].at < t_c && !hold) ++resumed;
    if (!hold_after && all[i].at > t_c && hold) hold_after = all[i].at - t_c;
  }
  EXPECT_GT(in_a, 100u);
  EXPECT_GT(ramp_index, 140u);
  EXPECT_GT(in_b, 100u);
  EXPECT_GT(held_empty, 10u) << "an empty setpoint holds";
  EXPECT_EQ(moving_empty, 0u) << "no command without HOLD while the setpoints are empty";
  EXPECT_GT(resumed, 10u) << "a setpoint after the empty ones ends the hold";
  // (b) ended exactly at the limits, reached at 50 deg/s from 14.9: > 0.9 s of slewing, not a jump.
  std::optional<std::size_t> first_at_limit;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (all[i].at > t_b && all[i].d.position_deg[0] == 60.0) {
      first_at_limit = i;
      break;
    }
  ASSERT_TRUE(first_at_limit);
  EXPECT_EQ(all[*first_at_limit].d.position_deg[1], 80.0);
  std::size_t slewing = 0;
  for (std::size_t i = 0; i < *first_at_limit; ++i)
    slewing += all[i].at > t_b && all[i].d.position_deg[0] > 14.9 && all[i].d.position_deg[0] < 60.0;
  EXPECT_GE(slewing, 85u) << "(60 - 14.9) / (50 deg/s / 100 Hz) = 90 ticks";
  // (c) HOLD after the last setpoint within the timeout; a margin for a loaded machine's scheduling.
  ASSERT_TRUE(hold_after);
  const double hold_s = std::chrono::duration<double>(*hold_after).count();
  EXPECT_LE(hold_s, timeout_s + 1.0);
  EXPECT_EQ(all.back().d.flags, udp::kHoldFlag);  // the last datagram (deactivation) says hold
  EXPECT_EQ(all.back().d.position_deg[0], 60.0);
  // Actuator state is the commanded state: the last one is where the command held.
  const auto st = states.items();
  ASSERT_FALSE(st.empty());
  ASSERT_EQ(st.back().position().size(), 2u);
  EXPECT_EQ(st.back().position()[0], 60.0);
  EXPECT_EQ(st.back().position()[1], 80.0);
  std::cout << all.size() << " drive datagrams; hold " << hold_s * 1000.0 << " ms after the last setpoint ("
            << "timeout " << timeout_s * 1000.0 << " ms)\n";
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
