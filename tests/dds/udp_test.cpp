// The UDP edges of the rig with the real programs on loopback (docs/UDP.md), domains 50-69:
//   (1) a motion-capture computer's stream: this test sends every sample of a bundled trial (arm and leg) as
//       sensor datagrams to rehab-sensor-bridge (source.kind=udp, port 0: the bridge says which on
//       diagnostics) with bad datagrams mixed in; every trial sample arrives on rt/rehab/arm|leg/joint_states
//       once, in order, seq contiguous, same values and stamps; each bad datagram is counted under its reason
//       and none is published (a NaN value travels as NaN, an out-of-range one as NaN: gaps, as in replay);
//   (2) a drive socket: rehab-actuator-bridge (backend=udp, no feedback) gets setpoints from this test's
//       writer thread and sends drive datagrams to a socket the test listens on: within the envelope of a
//       temporary limits file, the command reaches a setpoint inside the limits, stops at the soft limits
//       for one beyond them, holds on empty setpoints, latches a stop (HOLD|STOP) when they stop that only
//       a re-arm releases, and ramps out to three HOLD datagrams on SIGTERM. Phases are told apart by the
//       datagrams' content, never by when they arrived;
//   (3) the reference drive: the bridge against rehab-drive-sim (feedback on): the published state is the
//       measured one, the simulator's watchdog holds when the bridge is killed, its fault stops the bridge.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <thread>
#include <tuple>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostics.hpp"
#include "harness.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/params.hpp"
#include "rehab/components/udp_datagram.hpp"
#include "rehab/components/udp_socket.hpp"
#include "rehab/io/load.hpp"
#include "rehab/safety/joint_limits.hpp"
#include "rehab_msgs/msg/ActuatorSafetyPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sample_validator.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "udp_drive.hpp"

namespace rehab::components {
namespace {

// The actuator bridge's parameters the two drive tests share: a long setpoint deadline (5 s: only a
// deliberate pause reaches it), no stop for repeated clamping (the tests clamp on purpose), a short soft
// start, diagnostics at 5 Hz.
std::vector<std::string> with_drive_bridge_params(std::vector<std::string> args) {
  for (const char* p :
       {"protective_stop.setpoint_deadline_s=5.0", "protective_stop.max_limited_in_row=1000000",
        "soft_start.ramp_in_s=0.5", "diagnostics.period_s=0.2"})
    args.insert(args.end(), {"--param", p});
  return args;
}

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
  Participant participant(domain, "rehab_loopback", ParticipantSettings{}, "rehab/test");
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

  auto arm_msgs = arm.items();
  auto leg_msgs = leg.items();
  // The orderly shutdown (SIGINT) ended both streams normally: one end of stream each, after the samples.
  for (auto* msgs : {&arm_msgs, &leg_msgs}) {
    ASSERT_EQ(msgs->size(), n + 1);
    EXPECT_TRUE(is_end_of_stream(msgs->back()));
    msgs->pop_back();
  }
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
      ASSERT_TRUE(same_value(arm_msgs[i].position()[c], deg_to_wire(expected[i][c])))
          << "arm sample " << i << " " << kChannelNames[c] << ": " << arm_msgs[i].position()[c];
      ASSERT_TRUE(same_value(leg_msgs[i].position()[c], deg_to_wire(expected[i][2 + c])))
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
};

// A drive-command stream's datagrams one after another: the velocity the envelope allowed, and its
// change per period within the acceleration limit.
void expect_within_envelope(const std::vector<udp::DriveDatagram>& all, const safety::JointLimitSet& lim,
                            double rate_hz) {
  for (std::size_t i = 0; i < all.size(); ++i) {
    const udp::DriveDatagram& d = all[i];
    ASSERT_EQ(d.seq, all[0].seq + i) << "the drive got every datagram, in order";
    ASSERT_EQ(d.stream_id, all[0].stream_id);
    if (d.flags & udp::kStopFlag) {
      ASSERT_TRUE(d.flags & udp::kHoldFlag) << "STOP comes with HOLD, #" << i;
    }
    for (std::size_t j = 0; j < 2; ++j) {
      const safety::JointLimits& l = lim[j];
      EXPECT_GE(d.position_deg[j], l.min_position_deg + l.soft_margin_deg - 1e-9) << "soft limit, #" << i;
      EXPECT_LE(d.position_deg[j], l.max_position_deg - l.soft_margin_deg + 1e-9) << "soft limit, #" << i;
      EXPECT_LE(std::abs(d.velocity_deg_s[j]), l.max_velocity_deg_s * (1 + 1e-9)) << i;
      if (i > 0) {
        const double dv = d.velocity_deg_s[j] - all[i - 1].velocity_deg_s[j];
        EXPECT_LE(std::abs(dv), l.max_acceleration_deg_s2 / rate_hz * (1 + 1e-6) + 1e-9)
            << safety::kJointNames[j] << " acceleration, #" << i;
      }
    }
    if (i > 0) {
      EXPECT_EQ(d.time_ns - all[i - 1].time_ns, 10000000) << "control period";
    }
  }
}

// A setpoint stream the test keeps writing from a thread of its own at 200 Hz (the setpoints' DDS deadline
// is 30 ms): valid positions, empty ("no setpoint"), or paused (nothing written).
class SetpointStream final {
 public:
  explicit SetpointStream(Participant& participant) : writer_(participant, topics::kLegSetpoints) {
    thread_ = std::thread([this] {
      while (!stop_) {
        write_once();
        std::this_thread::sleep_for(5ms);
      }
    });
  }
  ~SetpointStream() {
    stop_ = true;
    thread_.join();
  }
  void move_to(std::array<double, 2> p) { set(Mode::kValid, p); }
  void empty() { set(Mode::kEmpty, {}); }
  void pause() { set(Mode::kPaused, {}); }
  std::size_t matched() const { return writer_.matched(); }

 private:
  enum class Mode { kPaused, kValid, kEmpty };
  void set(Mode m, std::array<double, 2> p) {
    std::lock_guard<std::mutex> lock(mutex_);
    mode_ = m;
    target_ = p;
  }
  void write_once() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (mode_ == Mode::kPaused) return;
    JS m;
    m.name({"left_hip_flexion", "left_knee_flexion"});
    if (mode_ == Mode::kValid) m.position({deg_to_wire(target_[0]), deg_to_wire(target_[1])});
    (void)writer_.write(m);
  }
  Writer<JS, JSP> writer_;
  std::mutex mutex_;
  Mode mode_ = Mode::kPaused;
  std::array<double, 2> target_{};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

using Safety = rehab_msgs::msg::ActuatorSafety;
using SafetyP = rehab_msgs::msg::ActuatorSafetyPubSubType;
namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;
using Command = rehab_msgs::msg::LifecycleCommand;
using CommandP = rehab_msgs::msg::LifecycleCommandPubSubType;

// A re-arm for the actuator bridge, as `rehab rearm` sends it.
bool write_rearm(Writer<Command, CommandP>& commands) {
  Command rearm;
  rearm.node("actuator_bridge");
  rearm.transition(rehab_msgs::msg::LifecycleCommand_Constants::REARM);
  return commands.write(rearm);
}

// The test's side of the actuator bridge: its joint states and safety states recorded, lifecycle commands
// and setpoints written.
int with_profiles(int domain) {
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  return domain;
}
struct ActuatorPeer final {
  explicit ActuatorPeer(int domain)
      : participant(with_profiles(domain), "rehab_loopback", ParticipantSettings{}, "rehab/test") {}
  Participant participant;
  Collector<JS> states;
  Collector<Safety> safety;
  Reader<JS, JSP> state_reader{participant, topics::kActuatorJointStates,
                               [this](JS&& m) { states.add(std::move(m)); }};
  Reader<Safety, SafetyP> safety_reader{participant, topics::kActuatorSafety,
                                        [this](Safety&& m) { safety.add(std::move(m)); }};
  Writer<Command, CommandP> commands{participant, topics::kLifecycleCommand};
  SetpointStream setpoints{participant};
};

// The joint limits of the drive tests: a slow hip (50 deg/s, 1000 deg/s^2), so that limited motion shows.
fs::path write_test_limits(const fs::path& dir) {
  const fs::path file = dir / "joint_limits.yaml";
  std::ofstream(file)
      << "joint_limits:\n"
         "  hip:\n    min_position_deg: -30.0\n    max_position_deg: 60.0\n"
         "    soft_margin_deg: 2.0\n    max_velocity_deg_s: 50.0\n"
         "    max_acceleration_deg_s2: 1000.0\n    max_jerk_deg_s3: 50000.0\n"
         "  knee:\n    min_position_deg: -5.0\n    max_position_deg: 80.0\n"
         "    soft_margin_deg: 2.0\n    max_velocity_deg_s: 100.0\n"
         "    max_acceleration_deg_s2: 2000.0\n    max_jerk_deg_s3: 100000.0\n"
         // The bridge reads the resisting-leg stops' bounds from the same file (docs/SAFETY.md).
         "interaction_limits:\n"
         "  hip: {max_torque_nm: 60.0, following_error_window_deg: 8.0, following_error_time_s: 0.1}\n"
         "  knee: {max_torque_nm: 40.0, following_error_window_deg: 8.0, following_error_time_s: 0.1}\n";
  return file;
}

bool near(const std::array<double, 2>& a, const std::array<double, 2>& b, double tol) {
  return std::abs(a[0] - b[0]) <= tol && std::abs(a[1] - b[1]) <= tol;
}

TEST(DdsUdp, ActuatorBridgeSendsTheLimitedCommandAndLatchesAStopWhenSetpointsStop) {
  const int domain = 60 + static_cast<int>(getpid() % 5);  // 60-64, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_udp_drive_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path limits_file = write_test_limits(dir);
  const safety::JointLimitSet lim = safety::load_joint_limits(limits_file.string());

  // The drive: a socket on an ephemeral loopback port, read by a thread until the test ends. It sends no
  // drive states (udp.feedback_port 0): the bridge's state is then its command.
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

  ActuatorPeer peer(domain);
  Collector<JS>& states = peer.states;
  Collector<Safety>& safety_msgs = peer.safety;
  Writer<Command, CommandP>& commands = peer.commands;
  SetpointStream& setpoints = peer.setpoints;

  // A long setpoint deadline (5 s, steady clock): only the deliberate pause of phase (d) may reach it, or the
  // setpoints' DDS deadline (30 ms, the QoS file), even when this test's thread is descheduled for a while.
  // Clamping on purpose in (b): no stop for repeated clamping.
  const double rate_hz = 100.0;
  ChildSet children(dir, 150s);
  Child& bridge = children.start(
      "actuator_bridge",
      with_drive_bridge_params({std::string(REHAB_BIN_DIR) + "/rehab-actuator-bridge", "--domain",
                                std::to_string(domain), "--param", "backend=udp", "--param",
                                "udp.drive_address=127.0.0.1", "--param",
                                "udp.drive_port=" + std::to_string(drive.local_port()), "--param",
                                "udp.feedback_port=0", "--param", "limits_file=" + limits_file.string()}));
  ASSERT_TRUE(children.wait_until(
      [&] {
        return setpoints.matched() >= 1 && peer.state_reader.matched() >= 1 && commands.matched() >= 1 &&
               !log.items().empty();
      },
      30s, "the bridge's readers and its first drive datagrams"));
  EXPECT_EQ(log.items().front().flags, udp::kHoldFlag) << "no setpoint yet: hold";
  auto latest_safety = [&]() -> std::optional<Safety> {
    const auto all = safety_msgs.items();
    if (all.empty()) return std::nullopt;
    return all.back();
  };
  // The first datagram at or after `from` that is at `p` (within tol) with these flags.
  auto find = [&](std::size_t from, std::array<double, 2> p, std::uint16_t flags, double tol = 1e-6) {
    const auto all = log.items();
    for (std::size_t i = from; i < all.size(); ++i)
      if (all[i].flags == flags && near(all[i].position_deg, p, tol)) return std::optional<std::size_t>(i);
    return std::optional<std::size_t>();
  };
  std::optional<std::size_t> at;
  auto wait_for = [&](std::size_t from, std::array<double, 2> p, std::uint16_t flags,
                      const std::string& what) {
    EXPECT_TRUE(children.wait_until([&] { return (at = find(from, p, flags)).has_value(); }, 30s, what));
    return at.value_or(0);
  };

  // (a) a setpoint within every limit: a soft start, then the command lands on it exactly and tracks.
  const std::array<double, 2> first = {10.0, 20.0};
  setpoints.move_to(first);
  const std::size_t tracked = wait_for(0, first, 0, "the command at the first setpoint");
  ASSERT_FALSE(HasFailure()) << children.logs();
  // (b) beyond the position limits (hip 60, knee 80): the command goes to the soft limits (58, 78), at
  // most 50 deg/s on the hip, and stays there.
  const std::array<double, 2> soft = {58.0, 78.0};
  setpoints.move_to({100.0, 170.0});  // within +/-pi rad, beyond the limits
  const std::size_t at_soft = wait_for(tracked, soft, 0, "the command at the soft limits");
  // (c) empty setpoints ("no setpoint"): HOLD without STOP, braking to standstill where it is.
  setpoints.empty();
  const std::size_t empty_hold = wait_for(at_soft, soft, udp::kHoldFlag, "HOLD on empty setpoints");
  std::this_thread::sleep_for(200ms);
  // ... then a setpoint again, somewhere new: a soft start to it.
  const std::array<double, 2> resumed = {30.0, 40.0};
  setpoints.move_to(resumed);
  const std::size_t resumed_at = wait_for(empty_hold, resumed, 0, "the command at the resumed setpoint");
  // (d) setpoints stop: a latched stop (HOLD|STOP), from the setpoints' DDS deadline or the setpoint
  // deadline; it persists when they come again.
  setpoints.pause();
  const std::size_t stopped_at =
      wait_for(resumed_at, resumed, udp::kHoldFlag | udp::kStopFlag, "HOLD|STOP after the setpoints stopped");
  ASSERT_TRUE(children.wait_until([&] { return latest_safety() && latest_safety()->state() == SC::STOPPED; },
                                  30s, "the stop at standstill on rt/rehab/actuator/safety"));
  const Safety stop_msg = *latest_safety();
  EXPECT_TRUE(stop_msg.cause() == SC::CAUSE_SETPOINT_DEADLINE || stop_msg.cause() == SC::CAUSE_DDS_DEADLINE ||
              stop_msg.cause() == SC::CAUSE_LIVELINESS_LOST)
      << stop_msg.cause_name() << ": " << stop_msg.detail();
  const std::array<double, 2> after_rearm = {20.0, 30.0};
  setpoints.move_to(after_rearm);
  std::this_thread::sleep_for(500ms);
  const std::size_t before_rearm = log.items().size();
  EXPECT_FALSE(find(stopped_at, after_rearm, 0, 5.0)) << "setpoints coming back do not release the stop";
  // (e) re-arm (LifecycleCommand REARM): a soft start from where the joints stopped to the live setpoint.
  ASSERT_TRUE(write_rearm(commands));
  const std::size_t rearmed_at =
      wait_for(before_rearm, after_rearm, 0, "the command at the setpoint after re-arm");
  ASSERT_TRUE(latest_safety() && latest_safety()->last_rearm_accepted())
      << latest_safety()->last_rearm_reason();
  // (f) SIGTERM while moving to a far setpoint: ramp-out (HOLD, braking within the envelope), then the three
  // HOLD datagrams at standstill.
  setpoints.move_to({50.0, 70.0});
  std::optional<std::size_t> moving;
  ASSERT_TRUE(children.wait_until(
      [&] {
        const auto all = log.items();
        for (std::size_t i = all.size(); i-- > rearmed_at;)
          if (all[i].flags == 0 && all[i].velocity_deg_s[0] > 20.0) return (moving = i).has_value();
        return false;
      },
      30s, "the command moving to the last setpoint"));
  bridge.signal(SIGTERM);
  const auto rc = bridge.wait_for_exit(15s);
  ASSERT_TRUE(rc.has_value()) << "actuator bridge did not exit on SIGTERM\n" << children.logs();
  EXPECT_EQ(*rc, 0) << children.logs();
  std::this_thread::sleep_for(100ms);  // the last datagrams are on loopback already; let the thread read them

  const auto all = log.items();
  EXPECT_EQ(log.malformed_count(), 0u);
  ASSERT_GT(all.size(), 200u);
  expect_within_envelope(all, lim, rate_hz);
  // (b) reached at the hip's velocity limit, never beyond the soft limits (checked above for every datagram).
  double peak_hip = 0.0;
  for (std::size_t i = tracked; i <= at_soft; ++i)
    peak_hip = std::max(peak_hip, std::abs(all[i].velocity_deg_s[0]));
  EXPECT_NEAR(peak_hip, 50.0, 1e-6) << "limited motion to the soft limits, at the velocity limit";
  // (c) from the first hold on empty setpoints nothing is sent without HOLD until the resumed setpoint.
  std::size_t i = empty_hold;
  for (; i < all.size() && all[i].flags == udp::kHoldFlag; ++i) {
  }
  EXPECT_GT(i - empty_hold, 10u) << "held for the 200 ms of empty setpoints";
  // (d) from the stop to the re-arm: HOLD|STOP, and at standstill nothing moves.
  std::size_t still = 0;
  for (std::size_t k = stopped_at + 1; k < all.size() && all[k].flags == (udp::kHoldFlag | udp::kStopFlag);
       ++k)
    if (all[k].velocity_deg_s == std::array<double, 2>{0.0, 0.0} &&
        all[k - 1].velocity_deg_s == std::array<double, 2>{0.0, 0.0}) {
      EXPECT_EQ(all[k].position_deg, all[k - 1].position_deg) << "moved while stopped, #" << k;
      ++still;
    }
  EXPECT_GT(still, 40u) << "stopped for the 500 ms before the re-arm";
  // (f) after the last tracking datagram: HOLD only (the ramp-out), ending with three at standstill.
  std::size_t last_tracking = 0;
  for (std::size_t k = 0; k < all.size(); ++k)
    if (all[k].flags == 0) last_tracking = k;
  EXPECT_GE(last_tracking, *moving);
  for (std::size_t k = last_tracking + 1; k < all.size(); ++k)
    EXPECT_EQ(all[k].flags, udp::kHoldFlag) << "ramp-out and deactivation datagram #" << k;
  const std::size_t n_hold = static_cast<std::size_t>(kDeactivationHoldDatagrams);
  ASSERT_GT(all.size() - last_tracking, n_hold + 1) << "a ramp-out before the final HOLDs";
  for (std::size_t k = all.size() - n_hold; k < all.size(); ++k) {
    EXPECT_EQ(all[k].velocity_deg_s, (std::array<double, 2>{0.0, 0.0})) << k;
    EXPECT_TRUE(near(all[k].position_deg, all[all.size() - n_hold - 1].position_deg, 1e-9)) << k;
  }
  EXPECT_NEAR(all[all.size() - n_hold - 1].velocity_deg_s[0], 0.0, 1e-9)
      << "the ramp-out ended at standstill";
  // The state is the command without feedback: the last published state is where the command stopped.
  const auto st = states.items();
  ASSERT_FALSE(st.empty());
  ASSERT_EQ(st.back().position().size(), 2u);
  std::cout << all.size() << " drive datagrams; peak hip " << peak_hip << " deg/s to the soft limits; "
            << still << " still periods while stopped (" << stop_msg.cause_name() << "); ramp-out of "
            << all.size() - last_tracking - 1 - n_hold << " periods\n";
  if (!HasFailure()) fs::remove_all(dir);
}

// A UDP port free on loopback now (bound and released): for a program that must be told its port.
std::uint16_t free_udp_port() { return UdpSocket::bind("127.0.0.1", 0, 0.01).local_port(); }

// The number after `key` in the first line of `log` that contains it (nullopt: no such line yet).
std::optional<double> number_after(const std::string& log, const std::string& key) {
  const auto at = log.find(key);
  if (at == std::string::npos) return std::nullopt;
  return std::strtod(log.c_str() + at + key.size(), nullptr);
}

// The real drive side: rehab-drive-sim behind rehab-actuator-bridge (backend udp, with feedback). Without a
// drive sending states the bridge does not activate; with one, the published joint state is the simulator's
// measurement (its own start posture, not udp.initial; not the command); a bridge killed with SIGKILL leaves
// the simulator holding by its watchdog (time measured and printed); a simulator fault latches the bridge's
// drive_fault stop, and a re-arm is refused while it lasts.
TEST(DdsUdp, ActuatorBridgeFollowsTheDriveSimulatorsMeasuredStateAndStopsOnItsFault) {
  const int domain = 65 + static_cast<int>(getpid() % 5);  // 65-69, see harness.hpp
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_udp_drive_sim_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path limits_file = write_test_limits(dir);

  ActuatorPeer peer(domain);
  Collector<JS>& states = peer.states;
  Collector<Safety>& safety_msgs = peer.safety;
  Writer<Command, CommandP>& commands = peer.commands;
  SetpointStream& setpoints = peer.setpoints;
  ChildSet children(dir, 150s);
  const std::string bin = REHAB_BIN_DIR;

  auto drive_sim = [&](const std::string& name, std::uint16_t port, std::uint16_t bridge_port,
                       std::vector<std::string> extra) -> Child& {
    std::vector<std::string> args = {bin + "/rehab-drive-sim",
                                     "--port",
                                     std::to_string(port),
                                     "--bridge-port",
                                     std::to_string(bridge_port),
                                     "--limits",
                                     limits_file.string(),
                                     "--initial-hip-deg",
                                     "5",
                                     "--initial-knee-deg",
                                     "15",
                                     "--run-s",
                                     "120"};
    args.insert(args.end(), extra.begin(), extra.end());
    return children.start(name, args);
  };
  auto actuator_bridge = [&](const std::string& name, std::uint16_t port,
                             std::uint16_t feedback_port) -> Child& {
    return children.start(
        name, with_drive_bridge_params(
                  {bin + "/rehab-actuator-bridge", "--domain", std::to_string(domain), "--param",
                   "backend=udp", "--param", "udp.drive_port=" + std::to_string(port), "--param",
                   "udp.feedback_port=" + std::to_string(feedback_port), "--param",
                   "udp.feedback_timeout_s=0.5", "--param", "limits_file=" + limits_file.string()}));
  };
  auto position = [](const JS& m) {
    return std::array<double, 2>{wire_to_deg(m.position()[0]), wire_to_deg(m.position()[1])};
  };

  // (0) No drive sending states: activation fails, naming the port, and the bridge exits non-zero.
  {
    const std::uint16_t silent = free_udp_port();
    Child& lone =
        children.start("actuator_bridge_no_drive",
                       {bin + "/rehab-actuator-bridge", "--domain", std::to_string(domain), "--param",
                        "backend=udp", "--param", "udp.drive_port=" + std::to_string(free_udp_port()),
                        "--param", "udp.feedback_port=" + std::to_string(silent), "--param",
                        "udp.feedback_wait_s=0.3", "--param", "limits_file=" + limits_file.string()});
    const auto rc = lone.wait_for_exit(30s);
    ASSERT_TRUE(rc.has_value()) << lone.log();
    EXPECT_NE(*rc, 0) << lone.log();
    EXPECT_NE(lone.log().find("no drive state from the drive on 127.0.0.1:" + std::to_string(silent)),
              std::string::npos)
        << lone.log();
    children.forget_last();
  }

  // (1) The first published state is the simulator's posture (5, 15), not udp.initial (0, 0), and the soft
  // start begins there.
  const std::uint16_t port1 = free_udp_port(), feedback1 = free_udp_port();
  Child& sim1 = drive_sim("drive_sim", port1, feedback1, {});
  Child& bridge1 = actuator_bridge("actuator_bridge", port1, feedback1);
  ASSERT_TRUE(children.wait_until([&] { return !states.items().empty() && setpoints.matched() >= 1; }, 30s,
                                  "the bridge's first joint state"))
      << children.logs();
  const JS first_state = states.items().front();
  ASSERT_EQ(first_state.position().size(), 2u);
  EXPECT_TRUE(near(position(first_state), {5.0, 15.0}, 1e-6))
      << position(first_state)[0] << ", " << position(first_state)[1] << " deg";
  ASSERT_FALSE(safety_msgs.items().empty());
  const Safety first_safety = in_degrees(safety_msgs.items().front());
  ASSERT_EQ(first_safety.command_position().size(), 2u);
  EXPECT_TRUE(
      near({first_safety.command_position()[0], first_safety.command_position()[1]}, {5.0, 15.0}, 1e-6))
      << "the envelope starts at the measured posture";

  // (2) Tracking a setpoint: the state converges on it, and while moving it is the measurement, which lags
  // the command (no state equals a command the envelope sent).
  const std::array<double, 2> target = {20.0, 30.0};
  setpoints.move_to(target);
  ASSERT_TRUE(children.wait_until(
      [&] {
        const auto st = states.items();
        return st.size() > 100 && near(position(st.back()), target, 0.05) &&
               std::abs(wire_to_deg(st.back().velocity()[0])) < 0.5;
      },
      30s, "the measured state at the setpoint"))
      << children.logs();
  std::set<std::array<double, 2>> commanded;
  for (const Safety& m : safety_msgs.items())
    if (m.command_position().size() == 2)
      commanded.insert({wire_to_deg(m.command_position()[0]), wire_to_deg(m.command_position()[1])});
  std::size_t moving = 0, equal_to_a_command = 0;
  for (const JS& m : states.items()) {
    if (std::abs(wire_to_deg(m.velocity()[0])) < 1.0) continue;
    ++moving;
    equal_to_a_command += commanded.count(position(m));
  }
  EXPECT_GT(moving, 20u) << "the hip moved 15 deg";
  EXPECT_EQ(equal_to_a_command, 0u) << "the state is measured, not the command";

  // (3) SIGKILL of the bridge: no last HOLD; the simulator's watchdog holds (50 ms at 100 Hz).
  bridge1.signal(SIGKILL);
  ASSERT_TRUE(bridge1.wait_for_exit(10s).has_value());
  auto forget = [&](Child& c) {  // an exit on purpose: no longer a failure of the children
    auto& all = children.all();
    all.erase(std::find_if(all.begin(), all.end(), [&](const auto& p) { return p.get() == &c; }));
  };
  forget(bridge1);
  std::optional<double> hold_ms;
  ASSERT_TRUE(
      children.wait_until([&] { return (hold_ms = number_after(sim1.log(), "watchdog hold ")).has_value(); },
                          10s, "the simulator's watchdog hold"))
      << sim1.log();
  EXPECT_GE(*hold_ms, 50.0 - 0.05) << "not before the watchdog time (printed to 0.1 ms)";
  // A bound on correctness (it held at its watchdog tick), not a latency target: one 5 ms tick, plus
  // whatever a loaded machine adds.
  EXPECT_LT(*hold_ms, 500.0);
  std::printf(
      "[ figures  ] bridge killed (SIGKILL): the drive simulator held %.1f ms after the last valid "
      "command (watchdog 50 ms, tick 5 ms)\n",
      *hold_ms);
  sim1.signal(SIGTERM);
  ASSERT_EQ(sim1.wait_for_exit(10s), std::optional<int>(0)) << sim1.log();
  EXPECT_NE(sim1.log().find(" 1 watchdog holds"), std::string::npos) << sim1.log();
  forget(sim1);

  // (4) A simulator that faults 2 s after its first command: the bridge latches drive_fault and a re-arm
  // is refused while the drive still reports FAULT.
  const std::uint16_t port2 = free_udp_port(), feedback2 = free_udp_port();
  const std::size_t before = safety_msgs.items().size();
  Child& sim2 = drive_sim("drive_sim_fault", port2, feedback2, {"--fault-after-s", "2"});
  Child& bridge2 = actuator_bridge("actuator_bridge_2", port2, feedback2);
  auto latest_safety = [&]() -> std::optional<Safety> {
    const auto all = safety_msgs.items();
    if (all.size() <= before) return std::nullopt;
    return all.back();
  };
  ASSERT_TRUE(children.wait_until(
      [&] {
        const auto l = latest_safety();
        return l && l->cause() == SC::CAUSE_DRIVE_FAULT && l->state() == SC::STOPPED;
      },
      30s, "the drive_fault stop at standstill"))
      << children.logs();
  const Safety stop = *latest_safety();
  EXPECT_NE(stop.detail().find("FAULT injected"), std::string::npos) << stop.detail();
  EXPECT_NE(sim2.log().find("FAULT injected"), std::string::npos) << sim2.log();
  bool tracked = false;  // it was moving normally before the fault
  for (const Safety& m : safety_msgs.items())
    tracked = tracked || (m.state() == SC::TRACKING && m.rearm_commands() == 0);
  EXPECT_TRUE(tracked);
  ASSERT_TRUE(
      children.wait_until([&] { return commands.matched() >= 1; }, 30s, "the bridge's command reader"));
  ASSERT_TRUE(write_rearm(commands));
  ASSERT_TRUE(children.wait_until([&] { return latest_safety() && latest_safety()->rearm_commands() == 1; },
                                  30s, "the re-arm's answer"));
  EXPECT_FALSE(latest_safety()->last_rearm_accepted()) << latest_safety()->last_rearm_reason();
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(latest_safety()->state(), SC::STOPPED) << "the fault still holds";
  bridge2.signal(SIGTERM);
  EXPECT_EQ(bridge2.wait_for_exit(15s), std::optional<int>(0)) << children.logs();
  sim2.signal(SIGTERM);
  EXPECT_EQ(sim2.wait_for_exit(10s), std::optional<int>(0)) << sim2.log();
  std::cout << "stop: " << stop.cause_name() << ": " << stop.detail() << "\n";
  if (!HasFailure()) fs::remove_all(dir);
}

// (4) The CiA 402 drives over CANopen (docs/DRIVES.md): rehab-actuator-bridge (backend cia402) and
// rehab-drive-sim --protocol cia402, CAN over UDP (cannelloni) on 127.0.0.1, domain 6 (harness.hpp). The
// drive's pcap trace shows the setpoint as RPDO1 target positions, bit for bit in counts, one per SYNC at
// the control rate; the published state is the measured position in radians. Killed, the bridge's heartbeat
// stops and the drives' own consumer (0x1016) faults them (0x6007 = 1). A drive's fault code comes to the
// bridge as an EMCY and latches drive_fault naming it; a re-arm is refused while the drive is in Fault.

// Frames of a pcap trace (LINKTYPE_CAN_SOCKETCAN, can_trace.hpp): 24-byte header, 32-byte records.
struct TracedFrame {
  double t = 0;
  std::uint32_t id = 0;
  std::array<std::uint8_t, 8> data{};
  std::uint8_t len = 0;
};
std::vector<TracedFrame> read_pcap(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<TracedFrame> out;
  auto u32le = [&](std::size_t o) {
    return std::uint32_t(std::uint8_t(b[o])) | std::uint32_t(std::uint8_t(b[o + 1])) << 8 |
           std::uint32_t(std::uint8_t(b[o + 2])) << 16 | std::uint32_t(std::uint8_t(b[o + 3])) << 24;
  };
  for (std::size_t o = 24; o + 32 <= b.size(); o += 32) {
    TracedFrame f;
    f.t = u32le(o) + u32le(o + 4) * 1e-6;
    // SocketCAN header: can_id big-endian, then len, 3 reserved bytes, 8 data bytes.
    f.id = (std::uint32_t(std::uint8_t(b[o + 16])) << 24 | std::uint32_t(std::uint8_t(b[o + 17])) << 16 |
            std::uint32_t(std::uint8_t(b[o + 18])) << 8 | std::uint32_t(std::uint8_t(b[o + 19]))) &
           0x7FF;
    f.len = std::uint8_t(b[o + 20]);
    for (int k = 0; k < 8; ++k) f.data[k] = std::uint8_t(b[o + 24 + k]);
    out.push_back(f);
  }
  return out;
}

TEST(DdsUdp, ActuatorBridgeDrivesTheReferenceCia402LegOverCannelloni) {
  const int domain = 6;  // harness.hpp: the CiA 402 test's own
  const fs::path dir = fs::temp_directory_path() / ("rehab_dds_cia402_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path limits_file = write_test_limits(dir);
  const std::string drives_file = std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/drives.yaml";
  const fs::path trace = dir / "drive.pcap";
  // The watchdog first: it then spans the peer's DDS participant too, from its creation to its deletion
  // (the test hung to its CTest timeout twice, in no bounded wait of its own: docs/RELIABILITY.md).
  ChildSet children(dir, 150s);
  ActuatorPeer peer(domain);
  const std::string bin = REHAB_BIN_DIR;
  auto forget = [&](Child& c) {
    auto& all = children.all();
    all.erase(std::find_if(all.begin(), all.end(), [&](const auto& p) { return p.get() == &c; }));
  };
  auto start_pair = [&](const std::string& tag, std::vector<std::string> sim_extra,
                        std::vector<std::string> bridge_extra = {}) {
    const std::uint16_t bridge_port = free_udp_port(), sim_port = free_udp_port();
    std::vector<std::string> sim_args = {
        bin + "/rehab-drive-sim",
        "--protocol",
        "cia402",
        "--can",
        "cannelloni:" + std::to_string(sim_port) + ":127.0.0.1:" + std::to_string(bridge_port),
        "--initial-hip-deg",
        "5",
        "--initial-knee-deg",
        "15",
        "--run-s",
        "120"};
    sim_args.insert(sim_args.end(), sim_extra.begin(), sim_extra.end());
    Child& sim = children.start("drive_sim_" + tag, sim_args);
    std::vector<std::string> bridge_args = with_drive_bridge_params(
        {bin + "/rehab-actuator-bridge", "--domain", std::to_string(domain), "--param", "backend=cia402",
         "--param",
         "can.interface=cannelloni:" + std::to_string(bridge_port) + ":127.0.0.1:" + std::to_string(sim_port),
         "--param", "cia402.drives_file=" + drives_file, "--param", "limits_file=" + limits_file.string()});
    // A drive silent for 100 ms (10 periods) is lost here, not the default 30 ms: on this shared machine a
    // process can stall for more than 20 ms (the 3-period bound is proven in process, label fault).
    bridge_args.insert(bridge_args.end(), {"--param", "cia402.drive_heartbeat_timeout_s=0.1"});
    bridge_args.insert(bridge_args.end(), bridge_extra.begin(), bridge_extra.end());
    Child& bridge = children.start("actuator_bridge_" + tag, bridge_args);
    return std::pair<Child*, Child*>{&sim, &bridge};
  };
  auto position = [](const JS& m) {
    return std::array<double, 2>{wire_to_deg(m.position()[0]), wire_to_deg(m.position()[1])};
  };

  // (1) Tracking: the measured state converges on the setpoint.
  // Plain names, not a structured binding: lambdas below capture them (C++17 clang cannot capture bindings).
  Child* sim1 = nullptr;
  Child* bridge1 = nullptr;
  std::tie(sim1, bridge1) = start_pair("1", {"--trace", trace.string()});
  ASSERT_TRUE(
      children.wait_until([&] { return !peer.states.items().empty() && peer.setpoints.matched() >= 1; }, 30s,
                          "the bridge's first joint state"))
      << children.logs();
  EXPECT_NE(bridge1->log().find("hip drive (node 2): 'rehab reference CiA 402 hip'"), std::string::npos)
      << bridge1->log();
  // The leg starts at (5, 15) deg. The reference leg has no holding brake: unpowered (from its power-on to
  // Operation enabled, the SDO configuration between) it sags under gravity; the soft start begins at the
  // measured posture, wherever that is.
  const auto first = position(peer.states.items().front());
  EXPECT_TRUE(near(first, {5.0, 15.0}, 20.0)) << first[0] << ", " << first[1];
  std::printf("[ figures  ] cia402: the unbraked leg sagged to hip %.2f, knee %.2f deg before enable\n",
              first[0], first[1]);
  const std::array<double, 2> target = {20.0, 30.0};
  peer.setpoints.move_to(target);
  ASSERT_TRUE(children.wait_until(
      [&] {
        const auto st = peer.states.items();
        return st.size() > 100 && near(position(st.back()), target, 0.05) &&
               std::abs(wire_to_deg(st.back().velocity()[0])) < 0.5;
      },
      30s, "the measured state at the setpoint"))
      << children.logs();
  std::this_thread::sleep_for(500ms);  // at rest at the setpoint
  const auto last_state = peer.states.items().back();
  EXPECT_NEAR(last_state.position()[0], 20.0 * M_PI / 180.0, 1e-3) << "radians on the topic";

  // (2) The bridge killed: the drives' consumer of its heartbeat (150 ms) faults them (0x6007 = 1).
  bridge1->signal(SIGKILL);
  ASSERT_TRUE(bridge1->wait_for_exit(10s).has_value());
  forget(*bridge1);
  ASSERT_TRUE(children.wait_until(
      [&] {
        return sim1->log().find("knee drive: master heartbeat lost") != std::string::npos &&
               sim1->log().find("knee drive: fault (") != std::string::npos;
      },
      10s, "the drive's abort-connection reaction"))
      << sim1->log();
  sim1->signal(SIGTERM);
  ASSERT_EQ(sim1->wait_for_exit(10s), std::optional<int>(0)) << sim1->log();
  forget(*sim1);

  // The trace: RPDO1 of node 2 (0x202: controlword, target position) once per SYNC (0x080) at 100 Hz; at
  // rest the target is the setpoint in counts, bit for bit: hip 20 deg = 20 / 360 * 131072 * 100 =
  // 728177.78 -> 728178 (direction +1, offset 0); knee 30 deg -> -(30 / 360 * 13107200) = -1092266.67 ->
  // -1092267 (direction -1).
  const std::vector<TracedFrame> frames = read_pcap(trace);
  std::vector<double> syncs;
  std::size_t rpdo_hip = 0;
  std::int32_t last_hip = 0, last_knee = 0;
  bool hip_seen = false;
  for (const TracedFrame& f : frames) {
    if (f.id == 0x080) syncs.push_back(f.t);
    auto counts = [&] {
      return static_cast<std::int32_t>(std::uint32_t(f.data[2]) | std::uint32_t(f.data[3]) << 8 |
                                       std::uint32_t(f.data[4]) << 16 | std::uint32_t(f.data[5]) << 24);
    };
    if (f.id == 0x202 && f.len == 6) {
      ++rpdo_hip;
      if (f.data[0] == 0x0F) last_hip = counts(), hip_seen = true;  // enable operation: following
    }
    if (f.id == 0x203 && f.len == 6 && f.data[0] == 0x0F) last_knee = counts();
  }
  ASSERT_TRUE(hip_seen) << frames.size() << " frames traced";
  EXPECT_EQ(last_hip, 728178);
  EXPECT_EQ(last_knee, -1092267);
  ASSERT_GT(syncs.size(), 100u);
  // One RPDO1 before each SYNC; the bridge killed between an RPDO and its SYNC leaves one RPDO without it.
  EXPECT_TRUE(rpdo_hip == syncs.size() || rpdo_hip == syncs.size() + 1)
      << rpdo_hip << " RPDO1, " << syncs.size() << " SYNC";
  std::vector<double> gaps;
  for (std::size_t k = 1; k < syncs.size(); ++k) gaps.push_back(syncs[k] - syncs[k - 1]);
  std::sort(gaps.begin(), gaps.end());
  const double median_ms = gaps[gaps.size() / 2] * 1e3;
  EXPECT_NEAR(median_ms, 10.0, 1.0) << "SYNC at the control rate";
  std::printf("[ figures  ] cia402 over cannelloni: %zu SYNCs, median SYNC interval %.2f ms, p99 %.2f ms\n",
              syncs.size(), median_ms, gaps[gaps.size() * 99 / 100] * 1e3);

  // (3) A drive fault code: EMCY to the bridge, drive_fault latched naming the code; re-arm refused while
  // the drive is in Fault.
  const std::size_t before = peer.safety.items().size();
  const fs::path bridge_trace = dir / "bridge.log";  // the bridge's own trace, candump format
  Child* sim2 = nullptr;
  Child* bridge2 = nullptr;
  std::tie(sim2, bridge2) =
      start_pair("2", {"--fault", "knee:0x2310@1.0"}, {"--param", "can.trace=" + bridge_trace.string()});
  auto latest_safety = [&]() -> std::optional<Safety> {
    const auto all = peer.safety.items();
    if (all.size() <= before) return std::nullopt;
    return all.back();
  };
  ASSERT_TRUE(children.wait_until(
      [&] {
        const auto l = latest_safety();
        return l && l->cause() == SC::CAUSE_DRIVE_FAULT;
      },
      30s, "the drive_fault stop"))
      << children.logs();
  const Safety stop = *latest_safety();
  EXPECT_NE(stop.detail().find("knee drive (node 3): drive_fault"), std::string::npos) << stop.detail();
  EXPECT_NE(stop.detail().find("EMCY 0x2310"), std::string::npos) << stop.detail();
  ASSERT_TRUE(children.wait_until([&] { return peer.commands.matched() >= 1; }, 30s, "the command reader"));
  ASSERT_TRUE(write_rearm(peer.commands));
  ASSERT_TRUE(children.wait_until([&] { return latest_safety() && latest_safety()->rearm_commands() == 1; },
                                  30s, "the re-arm's answer"));
  EXPECT_FALSE(latest_safety()->last_rearm_accepted()) << latest_safety()->last_rearm_reason();
  // That re-arm sent the fault reset (controlword bit 7's edge): the drive leaves Fault, its injected code
  // is gone, so the next re-arm is accepted and the drive climbs to Operation enabled again.
  ASSERT_TRUE(children.wait_until(
      [&] {
        return sim2->log().find("knee drive: switch_on_disabled", sim2->log().find("knee drive: fault (")) !=
               std::string::npos;
      },
      10s, "the drive out of Fault after the reset"))
      << sim2->log();
  std::this_thread::sleep_for(200ms);
  ASSERT_TRUE(write_rearm(peer.commands));
  ASSERT_TRUE(children.wait_until([&] { return latest_safety() && latest_safety()->rearm_commands() == 2; },
                                  30s, "the second re-arm's answer"));
  EXPECT_TRUE(latest_safety()->last_rearm_accepted()) << latest_safety()->last_rearm_reason();
  EXPECT_TRUE(children.wait_until(
      [&] {
        const std::string log = sim2->log();
        return log.find("knee drive: operation_enabled", log.find("knee drive: fault (")) !=
               std::string::npos;
      },
      10s, "the drive enabled again"))
      << sim2->log();
  std::cout << "stop: " << stop.cause_name() << ": " << stop.detail() << "\n";
  bridge2->signal(SIGTERM);
  EXPECT_EQ(bridge2->wait_for_exit(15s), std::optional<int>(0)) << children.logs();
  sim2->signal(SIGTERM);
  EXPECT_EQ(sim2->wait_for_exit(10s), std::optional<int>(0)) << sim2->log();
  forget(*bridge2);
  forget(*sim2);
  // The bridge's candump trace (written out at its exit) holds the knee's EMCY as it came, worked by hand:
  // COB-ID 0x080 + node 3 = 0x083; error code 0x2310 little-endian 10 23, error register 0x01, five zero
  // manufacturer bytes.
  {
    std::ifstream in(bridge_trace);
    const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(log.find(" 083#1023010000000000"), std::string::npos) << log.substr(0, 2000);
    EXPECT_NE(log.find(" 080#"), std::string::npos) << "the SYNCs";
  }

  // (4) The knee node silent (heartbeat, TPDOs, all): drive_fault naming the lost heartbeat; (5) a leg
  // resisting with far more than the knee drive's 64 N m while the joint follows the setpoint: a stop (the
  // bridge's following error, or the drive's own 0x8611 as drive_fault, whichever trips first).
  auto stop_of = [&](const std::string& tag, std::vector<std::string> sim_extra,
                     std::vector<std::string> bridge_extra = {}) {
    const std::size_t from = peer.safety.items().size();
    auto [sim, bridge] = start_pair(tag, std::move(sim_extra), std::move(bridge_extra));
    std::optional<Safety> out;
    EXPECT_TRUE(children.wait_until(
        [&] {
          const auto all = peer.safety.items();
          if (all.size() <= from || all.back().cause() == SC::CAUSE_NONE) return false;
          out = all.back();
          return true;
        },
        30s, "the stop (" + tag + ")"))
        << children.logs();
    bridge->signal(SIGTERM);
    EXPECT_EQ(bridge->wait_for_exit(15s), std::optional<int>(0)) << bridge->log();
    sim->signal(SIGTERM);
    EXPECT_EQ(sim->wait_for_exit(10s), std::optional<int>(0)) << sim->log();
    forget(*bridge);
    forget(*sim);
    return out;
  };
  // No setpoints from here on: a new bridge that never got one holds where the joint stands, and no DDS
  // deadline (armed by a first sample) can stop it before the cause under test does; the only torque beyond
  // gravity in (6) is the push.
  peer.setpoints.pause();
  const std::optional<Safety> silent = stop_of("3", {"--silence", "knee@1.0"});
  ASSERT_TRUE(silent.has_value());
  EXPECT_EQ(silent->cause(), SC::CAUSE_DRIVE_FAULT) << silent->detail();
  EXPECT_NE(silent->detail().find("knee drive (node 3): heartbeat lost (silent for more than 100 ms)"),
            std::string::npos)
      << silent->detail();
  std::cout << "stop: " << silent->cause_name() << ": " << silent->detail() << "\n";
  const std::optional<Safety> resisted = stop_of("4", {"--patient-torque", "0:-400@1.0"});
  ASSERT_TRUE(resisted.has_value());
  EXPECT_TRUE(resisted->cause() == SC::CAUSE_FOLLOWING_ERROR || resisted->cause() == SC::CAUSE_DRIVE_FAULT)
      << resisted->cause_name() << ": " << resisted->detail();
  std::cout << "stop: " << resisted->cause_name() << ": " << resisted->detail() << "\n";
  // (6) The interaction-torque stop on (the CiA 402 drive measures torque): a leg pushing 50 N m at the knee,
  // within the drive's 64 N m (it holds, no following error) and beyond the test limits' 40 N m.
  const std::optional<Safety> pushed =
      stop_of("5", {"--patient-torque", "0:50@1.0"}, {"--param", "protective_stop.interaction_torque=true"});
  ASSERT_TRUE(pushed.has_value());
  EXPECT_EQ(pushed->cause(), SC::CAUSE_INTERACTION_TORQUE)
      << pushed->cause_name() << ": " << pushed->detail();
  EXPECT_NE(pushed->detail().find("knee interaction torque"), std::string::npos) << pushed->detail();
  std::cout << "stop: " << pushed->cause_name() << ": " << pushed->detail() << "\n";
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
