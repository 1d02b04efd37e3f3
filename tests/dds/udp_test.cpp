// The UDP edges of the rig with the real programs on loopback (docs/UDP.md), domains 50-69:
//   (1) a motion-capture computer's stream: this test sends every sample of a bundled trial (arm and leg) as
//       sensor datagrams to rehab-sensor-bridge (source.kind=udp, port 0: the bridge says which on
//       diagnostics) with bad datagrams mixed in; every trial sample arrives on rt/rehab/arm|leg/joint_states
//       once, in order, seq contiguous, same values and stamps; each bad datagram is counted under its reason
//       and none is published (a NaN value travels as NaN, an out-of-range one as NaN: gaps, as in replay);
//   (2) a real drive: rehab-actuator-bridge (backend=udp) gets setpoints from this test's writer and sends
//       drive datagrams to a socket the test listens on: the command equals the setpoints, is limited in
//       position and velocity when they ask for more, holds on empty setpoints, holds after the setpoint
//       timeout when they stop, and ends with HOLD datagrams when deactivated while setpoints still flow.
//       Datagrams are told apart by their content (each phase moves to its own positions), never by when
//       they arrived: nothing here depends on the loaded machine's scheduling.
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
#include "rehab/components/params.hpp"
#include "rehab/components/udp_datagram.hpp"
#include "rehab/components/udp_socket.hpp"
#include "rehab/io/load.hpp"
#include "sample_validator.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "udp_drive.hpp"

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

// The plausible ranges the sensor bridge runs with: read from its params file as the bridge reads them.
ChannelRanges bridge_ranges() {
  Params p = Params::from_yaml_file(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/sensor_bridge.params.yaml",
                                    "sensor_bridge");
  return read_channel_ranges(p);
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
  const ChannelRanges ranges = bridge_ranges();
  std::uint64_t trial_nans = 0;
  for (std::size_t c = 0; c < kChannelCount; ++c)
    for (double v : trial.angles_deg[c]) {
      if (std::isnan(v))
        ++trial_nans;
      else
        ASSERT_TRUE(v >= ranges[c].min_deg && v <= ranges[c].max_deg) << kChannelNames[c] << " " << v;
    }
  ASSERT_GT(999.0, ranges[1].max_deg) << "the injected out-of-range elbow value must be out of range";

  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  Participant participant(domain, "rehab_loopback", "rehab/test");
  Collector<JS> arm, leg;
  Collector<Diag> diagnostics;
  Reader<JS, JSP> arm_reader(participant, topics::kArmJointStates, [&](JS&& m) { arm.add(std::move(m)); });
  Reader<JS, JSP> leg_reader(participant, topics::kLegJointStates, [&](JS&& m) { leg.add(std::move(m)); });
  Reader<Diag, DiagP> diag_reader(participant, topics::kDiagnostics,
                                  [&](Diag&& m) { diagnostics.add(std::move(m)); });

  ChildSet children(dir, 120s);
  Child& bridge = children.start(
      "sensor_bridge", {std::string(REHAB_BIN_DIR) + "/rehab-sensor-bridge", "--domain",
                        std::to_string(domain), "--source", "udp", "--param", "udp.port=0", "--param",
                        "replay.publish_leg=true", "--param", "diagnostics.period_s=0.2"});
  auto diag = [&](const std::string& key) { return latest(diagnostics, "sensor_bridge")[key]; };
  ASSERT_TRUE(children.wait_until(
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
  ASSERT_TRUE(children.wait_until(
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
      {"datagrams_dropped_queue_full", "0"},
      {"receive_errors", "0"},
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

// What the test's drive socket received, in order.
struct DriveLog final {
  std::mutex mutex;
  std::vector<udp::DriveDatagram> entries;
  std::uint64_t malformed = 0;
  std::vector<udp::DriveDatagram> items() {
    std::lock_guard<std::mutex> lock(mutex);
    return entries;
  }
  std::uint64_t malformed_count() {
    std::lock_guard<std::mutex> lock(mutex);
    return malformed;
  }
  // Whether a datagram at or after `from` is at `position` with (or without) HOLD; its index.
  std::optional<std::size_t> find(std::size_t from, std::array<double, 2> position, bool hold) {
    std::lock_guard<std::mutex> lock(mutex);
    for (std::size_t i = from; i < entries.size(); ++i)
      if (entries[i].position_deg == position && ((entries[i].flags & udp::kHoldFlag) != 0) == hold) return i;
    return std::nullopt;
  }
};

bool holds(const udp::DriveDatagram& d) { return (d.flags & udp::kHoldFlag) != 0; }

TEST(DdsUdp, ActuatorBridgeSendsTheLimitedCommandAndHoldsWhenSetpointsStop) {
  const int domain = 60 + static_cast<int>(getpid() % 10);  // 60-69, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_udp_drive_" + std::to_string(getpid()));
  fs::create_directories(dir);

  // The drive: a socket on an ephemeral loopback port, read by a thread until the test ends.
  UdpSocket drive = UdpSocket::bind("127.0.0.1", 0, 0.05, 1 << 20);
  DriveLog log;
  std::atomic<bool> stop{false};
  std::thread receiver([&] {
    std::vector<std::uint8_t> b(UdpSocket::kMaxDatagramBytes);
    while (!stop) {
      const auto n = drive.receive(b.data(), b.size());
      if (!n) continue;
      const auto d = udp::decode_drive(b.data(), *n);
      std::lock_guard<std::mutex> lock(log.mutex);
      if (d)
        log.entries.push_back(d.datagram);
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
  Collector<Diag> diagnostics;
  Reader<JS, JSP> state_reader(participant, topics::kActuatorJointStates,
                               [&](JS&& m) { states.add(std::move(m)); });
  Reader<Diag, DiagP> diag_reader(participant, topics::kDiagnostics,
                                  [&](Diag&& m) { diagnostics.add(std::move(m)); });
  Writer<JS, JSP> setpoints(participant, topics::kLegSetpoints);

  // A long setpoint timeout (5 s): only the deliberate stop of phase (c) may reach it, even when this test's
  // writing loop is descheduled for a while on a loaded machine.
  const double hip_vmax = 50.0, rate_hz = 100.0;
  ChildSet children(dir, 150s);
  Child& bridge = children.start(
      "actuator_bridge",
      {std::string(REHAB_BIN_DIR) + "/rehab-actuator-bridge", "--domain", std::to_string(domain), "--param",
       "backend=udp", "--param", "udp.drive_address=127.0.0.1", "--param",
       "udp.drive_port=" + std::to_string(drive.local_port()), "--param", "limits.hip.max_velocity_deg_s=50",
       "--param", "setpoint_timeout_s=5.0", "--param", "diagnostics.period_s=0.2"});
  ASSERT_TRUE(children.wait_until(
      [&] { return setpoints.matched() >= 1 && state_reader.matched() >= 1 && !log.items().empty(); }, 30s,
      "the bridge's setpoint reader and its first drive datagrams"));
  EXPECT_EQ(log.items().front().flags, udp::kHoldFlag);  // no setpoint yet: hold

  auto write = [&](std::array<double, 2> p) {
    JS m;
    m.name({"left_hip_flexion", "left_knee_flexion"});
    m.position({p[0], p[1]});
    EXPECT_TRUE(setpoints.write(m));
  };
  auto write_empty = [&] {
    JS m;
    m.name({"left_hip_flexion", "left_knee_flexion"});
    EXPECT_TRUE(setpoints.write(m));
  };
  // Writes `p` (again and again, so that a late-matching reader or a lost sample cannot stall the test)
  // until the drive got a datagram at `p` with or without HOLD. The bound is a test timeout, nothing else.
  auto write_until_sent = [&](std::array<double, 2> p, std::size_t from, const std::string& what) {
    std::optional<std::size_t> at;
    EXPECT_TRUE(children.wait_until(
        [&] {
          write(p);
          return (at = log.find(from, p, false)).has_value();
        },
        30s, what));
    return at;
  };

  // (a) a ramp within every limit (10 and 20 deg/s), starting where the drive is: sent exactly. Each
  // setpoint is written until the drive got it, so the whole ramp reaches the drive, in order.
  std::vector<std::array<double, 2>> ramp;
  for (int k = 0; k < 150; ++k) ramp.push_back({0.1 * k, 0.2 * k});
  std::size_t from = 0;
  for (const auto& p : ramp) {
    const auto at = write_until_sent(p, from, "ramp setpoint " + std::to_string(p[0]));
    ASSERT_TRUE(at);
    from = *at;
  }
  // (b) beyond the position limits (hip 60, knee 80): the command slews there at 50 deg/s and stops at them.
  const std::array<double, 2> at_limits = {60.0, 80.0};
  std::optional<std::size_t> first_at_limit;
  ASSERT_TRUE(children.wait_until(
      [&] {
        write({100.0, 200.0});
        return (first_at_limit = log.find(from, at_limits, false)).has_value();
      },
      30s, "the command at the position limits"));
  // (b2) empty setpoints ("no setpoint yet"): HOLD, though setpoints keep coming (no timeout) ...
  std::optional<std::size_t> empty_hold;
  ASSERT_TRUE(children.wait_until(
      [&] {
        write_empty();
        return (empty_hold = log.find(*first_at_limit, at_limits, true)).has_value();
      },
      30s, "a HOLD datagram while the setpoints are empty"));
  for (int k = 0; k < 20; ++k) {  // more empty setpoints: each must keep the hold
    write_empty();
    std::this_thread::sleep_for(10ms);
  }
  // ... then a setpoint again, somewhere new: the hold ends.
  const std::array<double, 2> resumed = {50.0, 70.0};
  const auto resumed_at = write_until_sent(resumed, *empty_hold, "the command at the resumed setpoint");
  ASSERT_TRUE(resumed_at);
  // (c) setpoints stop: HOLD once the timeout has passed (the bound is a test timeout, not a latency).
  ASSERT_TRUE(children.wait_until([&] { return log.find(*resumed_at, resumed, true).has_value(); }, 30s,
                                  "a HOLD datagram after the setpoints stopped"));
  auto diag = [&](const std::string& key) { return latest(diagnostics, "actuator_bridge")[key]; };
  ASSERT_TRUE(children.wait_until([&] { return diag("setpoint_timeouts") == "1"; }, 30s,
                                  "the setpoint timeout on diagnostics"));
  // Actuator state is the commanded state: where the command holds.
  ASSERT_TRUE(children.wait_until(
      [&] {
        const auto st = states.items();
        return !st.empty() && st.back().position().size() == 2 && st.back().position()[0] == resumed[0] &&
               st.back().position()[1] == resumed[1];
      },
      30s, "the actuator state at the held command"));
  // (d) deactivation (SIGTERM) while setpoints still flow: the bridge is tracking, not holding by timeout,
  // when it is told to stop; its last datagrams must be HOLD all the same.
  const std::array<double, 2> last_target = {40.0, 60.0};
  std::optional<std::size_t> moving;
  ASSERT_TRUE(children.wait_until(
      [&] {
        write(last_target);
        const auto all = log.items();
        for (std::size_t i = all.size(); i-- > *resumed_at;)
          if (!holds(all[i]) && all[i].position_deg[0] < resumed[0]) return (moving = i).has_value();
        return false;
      },
      30s, "the command moving to the last setpoint"));
  bridge.signal(SIGTERM);
  std::optional<int> rc;
  const auto end = SteadyClock::now() + 15s;
  while (!(rc = bridge.poll()) && SteadyClock::now() < end) {
    write(last_target);
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(rc.has_value()) << "actuator bridge did not exit on SIGTERM\n" << children.logs();
  EXPECT_EQ(*rc, 0) << children.logs();
  std::this_thread::sleep_for(100ms);  // the last datagrams are on loopback already; let the thread read them
  // The drive got at least every datagram the bridge's last diagnostics counted as sent (loopback).
  const std::uint64_t sent = [&]() -> std::uint64_t {
    const auto st = latest(diagnostics, "actuator_bridge");
    return st.count("drive_datagrams_sent") ? std::stoull(st.at("drive_datagrams_sent")) : 0;
  }();

  const auto all = log.items();
  EXPECT_EQ(log.malformed_count(), 0u);
  EXPECT_GE(all.size(), sent);
  ASSERT_GT(all.size(), 300u);
  for (std::size_t i = 0; i < all.size(); ++i) {
    const udp::DriveDatagram& d = all[i];
    ASSERT_EQ(d.seq, i) << "the drive got every datagram, in order";
    ASSERT_EQ(d.stream_id, all[0].stream_id);
    ASSERT_EQ(d.flags & udp::kStopFlag, 0);
    // Position and velocity limits on every command.
    EXPECT_GE(d.position_deg[0], -30.0);
    EXPECT_LE(d.position_deg[0], 60.0);
    EXPECT_GE(d.position_deg[1], -5.0);
    EXPECT_LE(d.position_deg[1], 80.0);
    EXPECT_LE(std::abs(d.velocity_deg_s[0]), hip_vmax * (1 + 1e-9)) << i;
    EXPECT_LE(std::abs(d.velocity_deg_s[1]), 600.0 * (1 + 1e-9)) << i;
    if (i > 0) {
      EXPECT_LE(std::abs(d.position_deg[0] - all[i - 1].position_deg[0]), hip_vmax / rate_hz + 1e-9) << i;
      EXPECT_EQ(d.time_ns - all[i - 1].time_ns, 10000000) << "control period";
    }
    if (holds(d)) {
      EXPECT_EQ(d.velocity_deg_s[0], 0.0);
      EXPECT_EQ(d.velocity_deg_s[1], 0.0);
      if (i > 0 && holds(all[i - 1])) {
        EXPECT_EQ(d.position_deg, all[i - 1].position_deg) << "a hold does not move";
      }
    }
  }
  // (a): up to the slew, every command without HOLD is one of the ramp's setpoints, bit for bit, in order.
  std::size_t ramp_index = 0, last_ramp = 0;
  for (std::size_t i = 0; i < all.size() && all[i].position_deg[0] <= ramp.back()[0]; ++i) {
    if (holds(all[i])) continue;
    std::size_t k = ramp_index;
    while (k < ramp.size() && ramp[k] != all[i].position_deg) ++k;
    ASSERT_LT(k, ramp.size()) << "command " << all[i].position_deg[0] << ", " << all[i].position_deg[1]
                              << " is not a ramp setpoint at or after #" << ramp_index;
    ramp_index = k;
    last_ramp = i;
  }
  EXPECT_EQ(ramp_index, ramp.size() - 1);
  // (b) ended exactly at the limits, reached at 50 deg/s from the ramp's end: a slew, not a jump.
  std::size_t slewing = 0;
  for (std::size_t i = last_ramp + 1; i < *first_at_limit; ++i) {
    EXPECT_FALSE(holds(all[i])) << i;
    slewing += all[i].position_deg[0] > ramp.back()[0] && all[i].position_deg[0] < 60.0;
  }
  EXPECT_GE(slewing, 85u) << "(60 - 14.9) / (50 deg/s / 100 Hz) = 90.2 ticks";
  // (b2) from the first empty setpoint's hold, nothing moves without HOLD until the resumed setpoint.
  std::size_t held_empty = 0;
  std::size_t i = *empty_hold;
  for (; i < all.size() && all[i].position_deg == at_limits; ++i) {
    EXPECT_TRUE(holds(all[i])) << "a command without HOLD while the setpoints are empty, #" << i;
    ++held_empty;
  }
  EXPECT_GE(held_empty, 1u);
  ASSERT_LT(i, all.size());
  EXPECT_FALSE(holds(all[i])) << "the resumed setpoint ends the hold";
  EXPECT_LT(all[i].position_deg[0], 60.0) << "toward the resumed setpoint";
  // (d) the last datagrams, sent on deactivation while the bridge was tracking: HOLD where it was.
  const std::size_t n_hold = static_cast<std::size_t>(kDeactivationHoldDatagrams);
  ASSERT_GT(all.size(), n_hold);
  for (std::size_t k = all.size() - n_hold; k < all.size(); ++k)
    EXPECT_EQ(all[k].flags, udp::kHoldFlag) << "deactivation datagram #" << k;
  EXPECT_GE(all.size() - n_hold - 1, *moving) << "the deactivation came after the tracking was seen";
  const udp::DriveDatagram& before = all[all.size() - n_hold - 1];
  EXPECT_FALSE(holds(before)) << "the bridge was tracking setpoints when it was deactivated";
  EXPECT_EQ(all.back().position_deg, before.position_deg) << "the hold is where the command was";
  std::cout << all.size() << " drive datagrams; " << held_empty << " held on empty setpoints, " << slewing
            << " slewing to the limits\n";
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
