// Fault tests of the actuator path (label fault, docs/SAFETY.md): the real component processes on loopback,
// faults made the hard way (kill -9, SIGSTOP, a crafted setpoint stream, an E-stop with the mapper down),
// and every outcome asserted on what the actuator bridge published, period by period:
//   the stop is latched with its cause within 30 ms of the missed deadline (the bridge's own measurement,
//   printed), the motion envelope is never left (the commanded position's finite differences and the
//   simulated joints' measured state), nothing moves after the stop until a re-arm, the re-arm is refused
//   while its cause persists, and the motion after it is a soft start.
// A stop before the fault (or after a re-arm) is the test's failure unless a real-time probe above the rig's
// priority saw the machine itself stall just before it (stall_probe.hpp, docs/RELIABILITY.md "The machine's
// own stalls"); such a stop is re-armed and tracking checked again.
// Domain 95 (harness.hpp) for every test: they run alone (RUN_SERIAL).
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>

#include "harness.hpp"
#include "model_fixture.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/safety/joint_limits.hpp"
#include "rehab_msgs/msg/ActuatorSafetyPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "safety_watch.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "stall_probe.hpp"

namespace rehab::components {
namespace {

using namespace dds_test;
using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;
namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;

constexpr double kPeriod = 0.01;  // the bridge's control.rate_hz = 100
const std::string kBin = REHAB_BIN_DIR;

safety::JointLimitSet rig_limits() {
  return safety::load_joint_limits(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml");
}

// Peak figures of a run, printed by each test.
struct EnvelopeFigures {
  std::array<double, 2> command_velocity{}, command_acceleration{}, measured_velocity{},
      measured_acceleration{};
  std::size_t periods = 0;
};

// Every limit of the envelope on the commands' own finite differences, and the measured joints within the
// position limits and near the velocity and acceleration limits (the simulated drive lags the command by a
// few hundredths of a degree: 10 % on the velocity, 50 % on a finite-difference acceleration).
void expect_within_envelope(const std::vector<Safety>& msgs, const std::vector<JS>& measured,
                            EnvelopeFigures& f) {
  const safety::JointLimitSet lim = rig_limits();
  const std::vector<Safety> cmd = per_period(msgs);
  f.periods = cmd.size();
  for (std::size_t k = 0; k < cmd.size(); ++k) {
    for (std::size_t j = 0; j < 2; ++j) {
      const safety::JointLimits& l = lim[j];
      const auto p = [&](std::size_t i) { return cmd[i].command_position()[j]; };
      ASSERT_GE(p(k), l.min_position_deg) << safety::kJointNames[j] << " period " << cmd[k].period();
      ASSERT_LE(p(k), l.max_position_deg) << safety::kJointNames[j] << " period " << cmd[k].period();
      const bool contiguous1 = k >= 1 && cmd[k].period() == cmd[k - 1].period() + 1;
      const bool contiguous2 = contiguous1 && k >= 2 && cmd[k - 1].period() == cmd[k - 2].period() + 1;
      const bool contiguous3 = contiguous2 && k >= 3 && cmd[k - 2].period() == cmd[k - 3].period() + 1;
      const double tol = 1e-6;
      if (contiguous1) {
        const double v = (p(k) - p(k - 1)) / kPeriod;
        f.command_velocity[j] = std::max(f.command_velocity[j], std::abs(v));
        ASSERT_LE(std::abs(v), l.max_velocity_deg_s * (1 + tol)) << safety::kJointNames[j] << " at " << k;
      }
      if (contiguous2) {
        const double a = (p(k) - 2 * p(k - 1) + p(k - 2)) / (kPeriod * kPeriod);
        f.command_acceleration[j] = std::max(f.command_acceleration[j], std::abs(a));
        ASSERT_LE(std::abs(a), l.max_acceleration_deg_s2 * (1 + tol) + 1e-3)
            << safety::kJointNames[j] << " at " << k;
      }
      if (contiguous3) {
        const double jerk = (p(k) - 3 * p(k - 1) + 3 * p(k - 2) - p(k - 3)) / (kPeriod * kPeriod * kPeriod);
        ASSERT_LE(std::abs(jerk), l.max_jerk_deg_s3 * (1 + tol) + 1.0)
            << safety::kJointNames[j] << " at " << k;
      }
    }
  }
  for (std::size_t k = 0; k < measured.size(); ++k) {
    ASSERT_EQ(measured[k].position().size(), 2u);
    for (std::size_t j = 0; j < 2; ++j) {
      const safety::JointLimits& l = lim[j];
      const double p = measured[k].position()[j];
      ASSERT_GE(p, l.min_position_deg) << "measured " << safety::kJointNames[j] << " at " << k;
      ASSERT_LE(p, l.max_position_deg) << "measured " << safety::kJointNames[j] << " at " << k;
      const double v = measured[k].velocity()[j];
      f.measured_velocity[j] = std::max(f.measured_velocity[j], std::abs(v));
      EXPECT_LE(std::abs(v), 1.1 * l.max_velocity_deg_s)
          << "measured " << safety::kJointNames[j] << " at " << k;
      if (k >= 2) {
        const double a =
            (p - 2 * measured[k - 1].position()[j] + measured[k - 2].position()[j]) / (kPeriod * kPeriod);
        f.measured_acceleration[j] = std::max(f.measured_acceleration[j], std::abs(a));
        EXPECT_LE(std::abs(a), 1.5 * l.max_acceleration_deg_s2)
            << "measured " << safety::kJointNames[j] << " at " << k;
      }
    }
  }
}

void print(const std::string& test, const EnvelopeFigures& f) {
  std::printf(
      "[ figures  ] %s: %zu periods; peak commanded hip %.1f deg/s %.0f deg/s^2, knee %.1f deg/s %.0f "
      "deg/s^2; peak measured hip %.1f deg/s %.0f deg/s^2, knee %.1f deg/s %.0f deg/s^2\n",
      test.c_str(), f.periods, f.command_velocity[0], f.command_acceleration[0], f.command_velocity[1],
      f.command_acceleration[1], f.measured_velocity[0], f.measured_acceleration[0], f.measured_velocity[1],
      f.measured_acceleration[1]);
}

// The calling thread at SCHED_FIFO 10 (the rig's components' priority, harness.hpp realtime()) while in
// scope, where the system grants it; back to its former policy after.
class RealtimeScope final {
 public:
  RealtimeScope() {
    pthread_getschedparam(pthread_self(), &policy_, &param_);
    sched_param rt{};
    rt.sched_priority = 10;
    granted_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &rt) == 0;
  }
  ~RealtimeScope() {
    if (granted_) pthread_setschedparam(pthread_self(), policy_, &param_);
  }
  RealtimeScope(const RealtimeScope&) = delete;
  RealtimeScope& operator=(const RealtimeScope&) = delete;

 private:
  int policy_ = SCHED_OTHER;
  sched_param param_{};
  bool granted_ = false;
};

// One test's rig: its own domain, temp dir, children, and a participant that records the actuator's state.
class Rig {
 public:
  Rig(int domain, const std::string& name)
      : domain_(domain),
        dir_(fs::temp_directory_path() / ("rehab_fault_" + name + "_" + std::to_string(getpid()))),
        children_((fs::create_directories(dir_), dir_), 150s) {
    load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
    participant_ =
        std::make_unique<Participant>(domain_, "rehab_loopback", ParticipantSettings{}, "rehab/fault_test");
    safety_ = std::make_unique<SafetyWatch>(*participant_);
    joints_reader_ = std::make_unique<Reader<JS, JSP>>(*participant_, topics::kActuatorJointStates,
                                                       [this](JS&& m) { joints_.add(std::move(m)); });
  }

  std::string dom() const { return std::to_string(domain_); }
  const fs::path& dir() const { return dir_; }
  ChildSet& children() { return children_; }
  Participant& participant() { return *participant_; }

  fs::path model() { return seven_walk_model(dir_ / "model.yaml"); }
  Child& actuator(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {
        kBin + "/rehab-actuator-bridge", "--domain", dom(), "--param", "soft_start.ramp_in_s=0.5", "--param",
        "sim.initial.knee_deg=5"};
    args.insert(args.end(), extra.begin(), extra.end());
    return children_.start("actuator_bridge", realtime(args));
  }
  Child& mapper(const fs::path& model, const std::string& name = "mapper") {
    return children_.start(name,
                           realtime({kBin + "/rehab-mapper", "--domain", dom(), "--model", model.string()}));
  }
  // The mapper and the actuator bridge in one rehab-rig process (docs/COMPONENTS.md "Composition"), with
  // the parameters the separate processes get above.
  Child& composed_mapper_and_actuator(const fs::path& model) {
    return children_.start(
        "rig", realtime({kBin + "/rehab-rig", "--domain", dom(), "--component", "actuator_bridge",
                         "--component", "mapper", "--param", "actuator_bridge:soft_start.ramp_in_s=0.5",
                         "--param", "actuator_bridge:sim.initial.knee_deg=5", "--param",
                         "mapper:model.file=" + model.string()}));
  }
  Child& sensor() {
    return children_.start("sensor_bridge", realtime({kBin + "/rehab-sensor-bridge", "--domain", dom(),
                                                      "--file", bandai(8), "--loop"}));
  }
  // The walking session: actuator bridge, mapper with a fresh model, the sensor bridge replaying a walk in a
  // loop in real time; returns once the joints have tracked for 1.5 s.
  struct Session {
    fs::path model;
    Child& mapper;
    Child& sensor;
  };
  Session walking() {
    const fs::path m = model();
    actuator();
    Child& map = mapper(m);
    Child& sen = sensor();
    // A stop before the fault is made is a failure unless the machine explains it (StallProbe: a stream
    // stop after a CPU lost a sample period just before it; CI's virtual machines do); such a stop is
    // re-armed and the walk waited for again.
    (void)wait_tracking(150, 60s);
    return {m, map, sen};
  }
  // The joints track for `periods` periods in a row, within `timeout`. A stop after the `stops_before`-th
  // (default: those latched so far) is the test's failure unless the machine explains it (printed); then it
  // is re-armed (setpoints are flowing) and tracking waited for again, for at most kMachineStops such stops.
  static constexpr int kMachineStops = 3;
  bool wait_tracking(std::size_t periods, std::chrono::milliseconds timeout,
                     std::optional<std::uint64_t> stops_so_far = std::nullopt) {
    std::uint64_t stops_before = stops_so_far ? *stops_so_far : latest() ? latest()->stops() : 0;
    for (int rearms = 0;; ++rearms) {
      const bool ok = children_.wait_until(
          [&] {
            const auto l = latest();
            return tracked_for(periods) || (l && l->state() == SC::STOPPED && l->stops() > stops_before);
          },
          timeout, "tracking");
      if (!ok || tracked_for(periods)) return ok;
      const std::vector<Safety> stops = stops_since(safety(), stops_before);
      for (const Safety& stop : stops)
        if (!expect_machine_stop(stop)) return false;
      if (rearms >= kMachineStops) {
        ADD_FAILURE() << "more than " << kMachineStops << " stops the machine explains\n" << children_.logs();
        return false;
      }
      stops_before = latest()->stops();
      const auto r = cli("rearm_after_stall_" + std::to_string(rearms), {"rearm", "--domain", dom()});
      if (r.first != 0) {
        ADD_FAILURE() << "re-arm after the machine's stop refused:\n" << r.second << children_.logs();
        return false;
      }
    }
  }
  // `stop` (the first message of a protective stop) is the machine's: a stream stop that StallProbe
  // explains. Printed either way; a failure of the test when not.
  bool expect_machine_stop(const Safety& stop) {
    const auto lost = probe_.stalled_within(stamp_wall_time(stop.header().stamp()), StallProbe::kStopWindow);
    std::printf(
        "[ figures  ] a stop (%s: %s) after the machine stalled for %.1f ms in the 200 ms before (real-time "
        "probe: %s)\n",
        stop.cause_name().c_str(), stop.detail().c_str(), static_cast<double>(lost.count()) / 1000.0,
        probe_.realtime() ? "yes" : "no");
    const bool machine =
        is_stream_cause(stop.cause()) && probe_.explains_stop_at(stamp_wall_time(stop.header().stamp()));
    EXPECT_TRUE(machine) << "a stop that the machine does not explain: " << stop.cause_name() << ": "
                         << stop.detail() << "; the real-time probe of the CPU stalled most lost "
                         << lost.count() << " us in the 200 ms before it\n"
                         << children_.logs();
    return machine;
  }
  const StallProbe& probe() const { return probe_; }
  // A `rehab` CLI run to its end: its exit status and output.
  std::pair<int, std::string> cli(const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), kBin + "/rehab");
    Child c(name, args, dir_ / (name + ".log"));
    const auto rc = c.wait_for_exit(30s);
    return {rc.value_or(-1), c.log()};
  }

  std::vector<Safety> safety() { return safety_->all(); }
  std::vector<JS> joints() { return in_degrees(joints_.items()); }
  std::optional<Safety> latest() { return safety_->latest(); }
  bool wait_state(std::uint8_t state, std::chrono::milliseconds timeout, const std::string& what) {
    return children_.wait_until(
        [&] {
          const auto l = latest();
          return l && l->state() == state;
        },
        timeout, what);
  }
  bool tracked_for(std::size_t periods) { return safety_->tracked_for(periods); }

 private:
  int domain_;
  fs::path dir_;
  ChildSet children_;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<SafetyWatch> safety_;
  Collector<JS> joints_;
  std::unique_ptr<Reader<JS, JSP>> joints_reader_;
  StallProbe probe_;  // from the rig's start: the machine's stalls before any stop of the test
};

// After the first message in `state`, the commanded position does not move for as long as the state lasts.
// Only messages from the `min_stops`-th stop on count (a stop before the fault was re-armed).
void expect_still_while(const std::vector<Safety>& msgs, std::uint8_t state, std::size_t& still_periods,
                        std::uint64_t min_stops = 0) {
  const std::vector<Safety> cmd = per_period(msgs);
  std::optional<std::array<double, 2>> at;
  still_periods = 0;
  for (const Safety& m : cmd) {
    if (m.stops() < min_stops) continue;
    if (m.state() != state) {
      if (at) break;
      continue;
    }
    const std::array<double, 2> p = {m.command_position()[0], m.command_position()[1]};
    if (!at) at = p;
    EXPECT_EQ(p, *at) << "moved while " << m.state_name() << " at period " << m.period();
    ++still_periods;
  }
}

// After `fault`: the stop at standstill, caused by the lost stream, within 30 ms of the missed deadline (the
// bridge's own measurement, printed).
std::optional<Safety> expect_stream_stop(Rig& rig, const std::string& fault) {
  if (!rig.wait_state(SC::STOPPED, 5s, "the protective stop at standstill after " + fault))
    return std::nullopt;
  const Safety stop = *rig.latest();
  EXPECT_TRUE(is_stream_cause(stop.cause())) << stop.cause_name() << ": " << stop.detail();
  std::printf("[ figures  ] %s: stop %.1f ms after the missed deadline (%s: %s)\n", fault.c_str(),
              stop.deadline_stop_latency_s() * 1e3, stop.cause_name().c_str(), stop.detail().c_str());
  // Later than 30 ms only when the machine did not run the bridge meanwhile (StallProbe, printed).
  if (stop.deadline_stop_latency_s() > 0.030) {
    const auto t = stamp_wall_time(stop.header().stamp());
    std::printf("[ figures  ] %s: the machine stalled for %.1f ms in the 200 ms before the stop\n",
                fault.c_str(),
                static_cast<double>(rig.probe().stalled_within(t, StallProbe::kStopWindow).count()) / 1000.0);
    EXPECT_TRUE(rig.probe().explains_stop_at(t))
        << "stop " << stop.deadline_stop_latency_s() * 1e3 << " ms after the missed deadline";
  }
  return stop;
}

// The mapper killed with SIGKILL mid-session; re-arm refused while no setpoint comes; the mapper restarted,
// re-arm accepted, and the motion after it is a soft start from the standstill.
TEST(SafetyFault, KillMapperStopsAndOnlyRearmAfterRestartMovesAgain) {
  Rig rig(95, "kill_mapper");
  const Rig::Session session = rig.walking();
  ASSERT_FALSE(HasFailure());
  const std::uint64_t fault_stop = rig.latest()->stops() + 1;
  session.mapper.signal(SIGKILL);
  ASSERT_TRUE(session.mapper.wait_for_exit(5s));
  rig.children().all().erase(std::find_if(rig.children().all().begin(), rig.children().all().end(),
                                          [&](const auto& c) { return c.get() == &session.mapper; }));
  ASSERT_TRUE(expect_stream_stop(rig, "kill -9 mapper"));

  std::this_thread::sleep_for(500ms);
  const auto refused = rig.cli("rearm_refused", {"rearm", "--domain", rig.dom(), "--timeout", "10"});
  EXPECT_EQ(refused.first, 1) << refused.second;
  // The cause persists: no setpoint comes (or, first, the dead writer's liveliness is still lost).
  EXPECT_TRUE(refused.second.find("setpoints still missing") != std::string::npos ||
              refused.second.find("liveliness is still lost") != std::string::npos)
      << refused.second;
  EXPECT_EQ(rig.latest()->state(), SC::STOPPED);

  rig.mapper(session.model, "mapper_restarted");
  // Setpoints flow again, and the joints stay where they stopped: nothing upstream releases the stop.
  std::this_thread::sleep_for(3s);
  ASSERT_EQ(rig.latest()->state(), SC::STOPPED) << rig.children().logs();
  const auto rearmed = rig.cli("rearm", {"rearm", "--domain", rig.dom(), "--timeout", "10"});
  ASSERT_EQ(rearmed.first, 0) << rearmed.second << rig.children().logs();
  ASSERT_TRUE(rig.wait_tracking(50, 30s, fault_stop));

  const auto msgs = rig.safety();
  std::size_t still = 0;
  expect_still_while(msgs, SC::STOPPED, still, fault_stop);
  EXPECT_GT(still, 300u) << "stopped for the whole time before the re-arm";
  // The soft start: the first ramping period moves the joint by less than a degree.
  const auto cmd = per_period(msgs);
  const auto first_ramp = std::find_if(cmd.begin(), cmd.end(), [&](const Safety& m) {
    return m.state() == SC::RAMPING_IN && m.stops() == fault_stop;
  });
  ASSERT_NE(first_ramp, cmd.end());
  ASSERT_NE(first_ramp, cmd.begin());
  for (std::size_t j = 0; j < 2; ++j)
    EXPECT_LT(std::abs(first_ramp->command_position()[j] - std::prev(first_ramp)->command_position()[j]),
              1.0);
  EnvelopeFigures f;
  expect_within_envelope(msgs, rig.joints(), f);
  print("kill -9 mapper", f);
}

TEST(SafetyFault, KillSensorBridgeStops) {
  Rig rig(95, "kill_sensor");
  const Rig::Session session = rig.walking();
  ASSERT_FALSE(HasFailure());
  const std::uint64_t fault_stop = rig.latest()->stops() + 1;
  session.sensor.signal(SIGKILL);
  ASSERT_TRUE(session.sensor.wait_for_exit(5s));
  rig.children().forget_last();
  ASSERT_TRUE(expect_stream_stop(rig, "kill -9 sensor bridge"));
  // A new sensor bridge: the mapper publishes again, the actuator stays stopped.
  rig.sensor();
  std::this_thread::sleep_for(2s);
  EXPECT_EQ(rig.latest()->state(), SC::STOPPED);
  std::size_t still = 0;
  expect_still_while(rig.safety(), SC::STOPPED, still, fault_stop);
  EXPECT_GT(still, 150u);
  EnvelopeFigures f;
  expect_within_envelope(rig.safety(), rig.joints(), f);
  print("kill -9 sensor bridge", f);
}

TEST(SafetyFault, FrozenMapperStopsAndStaysStoppedWhenItThaws) {
  Rig rig(95, "sigstop");
  const Rig::Session session = rig.walking();
  ASSERT_FALSE(HasFailure());
  session.mapper.signal(SIGSTOP);
  const auto stop = expect_stream_stop(rig, "SIGSTOP mapper");
  session.mapper.signal(SIGCONT);
  ASSERT_TRUE(stop);
  std::this_thread::sleep_for(2s);  // the thawed mapper's backlog and live stream arrive: no motion
  EXPECT_EQ(rig.latest()->state(), SC::STOPPED);
  const auto rearmed = rig.cli("rearm", {"rearm", "--domain", rig.dom()});
  ASSERT_EQ(rearmed.first, 0) << rearmed.second;
  ASSERT_TRUE(rig.wait_tracking(50, 30s, stop->stops()));
  std::size_t still = 0;
  expect_still_while(rig.safety(), SC::STOPPED, still);
  EnvelopeFigures f;
  expect_within_envelope(rig.safety(), rig.joints(), f);
  print("SIGSTOP mapper", f);
}

// The composed rig (mapper and actuator bridge in one process): the mapper's part starved mid-session (its
// arm stream stopped without an end of stream: the sensor bridge frozen with SIGSTOP), so no setpoint comes
// while the process runs on. The actuator's setpoint deadline still latches the stop, within 30 ms, and it
// stays stopped when the stream comes back until a re-arm, after which it tracks again within the envelope.
TEST(SafetyFault, ComposedRigStarvedMapperStopsAndStaysStoppedUntilRearm) {
  Rig rig(95, "composed");
  const fs::path model = rig.model();
  Child& composed = rig.composed_mapper_and_actuator(model);
  Child& sensor = rig.sensor();
  (void)rig.wait_tracking(150, 60s);
  ASSERT_FALSE(HasFailure()) << rig.children().logs();
  sensor.signal(SIGSTOP);
  const auto stop = expect_stream_stop(rig, "composed rig, arm stream stopped");
  sensor.signal(SIGCONT);
  ASSERT_TRUE(stop) << rig.children().logs();
  EXPECT_FALSE(composed.wait_for_exit(0ms).has_value()) << "the composed process runs on";
  std::this_thread::sleep_for(2s);  // the thawed stream's backlog and live samples arrive: no motion
  EXPECT_EQ(rig.latest()->state(), SC::STOPPED);
  const auto rearmed = rig.cli("rearm", {"rearm", "--domain", rig.dom()});
  ASSERT_EQ(rearmed.first, 0) << rearmed.second;
  ASSERT_TRUE(rig.wait_tracking(50, 30s, stop->stops()));
  std::size_t still = 0;
  expect_still_while(rig.safety(), SC::STOPPED, still);
  EXPECT_GT(still, 100u) << "standstill for the 2 s before the re-arm";
  EnvelopeFigures f;
  expect_within_envelope(rig.safety(), rig.joints(), f);
  print("composed rig, arm stream stopped", f);
}

// A setpoint stream written to breach every limit, straight onto the bridge's topic: steps, overspeed,
// alternating limits, then NaN, inf and wrong sizes; re-armed between the stops they cause.
TEST(SafetyFault, CraftedSetpointStreamsNeverLeaveTheEnvelope) {
  Rig rig(95, "crafted");
  // This test writes the stream itself: a 0.5 s setpoint deadline, so that its own writing loop being
  // descheduled on a loaded machine is not taken for a lost stream (the deadline has its own tests).
  rig.actuator({"--param", "protective_stop.setpoint_deadline_s=0.5"});
  // The DDS deadline of the setpoints (100 ms, the QoS) still holds: this test writes them as the mapper
  // would, at the mapper's real-time priority where the system grants it (harness.hpp realtime()), so that
  // the machine's other processes do not make it miss one (seen: a dds_deadline stop with two nice 19 busy
  // loops and other builds beside it). The threads it starts inherit the priority.
  const RealtimeScope realtime_writer;
  Writer<JS, JSP> writer(rig.participant(), topics::kLegSetpoints);
  ASSERT_TRUE(rig.children().wait_until([&] { return writer.matched() >= 1 && rig.latest().has_value(); },
                                        30s, "the actuator bridge"));
  std::uint64_t seq = 0;
  // Positions in the wire's units (radians) as given...
  const auto send_wire = [&](std::vector<double> wire,
                             std::vector<std::string> names = {"left_hip_flexion", "left_knee_flexion"}) {
    JS m;
    m.header().frame_id("seq=" + std::to_string(seq++));
    m.name(names);
    m.position(wire);
    ASSERT_TRUE(writer.write(m));
  };
  // ... or in degrees, as the test's limits are.
  const auto send = [&](std::vector<double> deg,
                        std::vector<std::string> names = {"left_hip_flexion", "left_knee_flexion"}) {
    for (double& p : deg) p = deg_to_wire(p);
    send_wire(deg, names);
  };
  // 100 Hz for `seconds`, from a generator of the period index.
  const auto stream = [&](double seconds, const std::function<std::vector<double>(int)>& gen) {
    auto next = SteadyClock::now();
    for (int k = 0; k < static_cast<int>(seconds * 100); ++k) {
      send(gen(k));
      next += 10ms;
      std::this_thread::sleep_until(next);
    }
  };
  const auto rearm = [&](const std::string& name) {
    // Setpoints keep coming while re-arming (a re-arm without them is refused for a stream stop).
    std::atomic<bool> done{false};
    std::thread keep([&] {
      while (!done) {
        send({10.0, 20.0});
        std::this_thread::sleep_for(10ms);
      }
    });
    const auto r = rig.cli(name, {"rearm", "--domain", rig.dom()});
    done = true;
    keep.join();
    return r;
  };
  stream(1.0, [](int) { return std::vector<double>{10.0, 20.0}; });
  ASSERT_EQ(rig.latest()->state(), SC::TRACKING) << rig.children().logs();
  // Steps and overspeed: limited motion, no stop (each settles within max_limited_in_row periods).
  stream(1.0, [](int k) {
    return k < 50 ? std::vector<double>{40.0, 70.0} : std::vector<double>{-20.0, 0.0};
  });
  stream(1.0, [](int k) { return std::vector<double>{-20.0 + 0.2 * k * 60.0 / 20.0, 5.0}; });  // 600 deg/s
  // Alternating between the limits every period: limited every period, then the repeated-clamping stop.
  stream(1.0, [](int k) {
    return k % 2 ? std::vector<double>{60.0, 80.0} : std::vector<double>{-30.0, -5.0};
  });
  ASSERT_TRUE(rig.wait_state(SC::STOPPED, 3s, "the repeated-clamping stop"));
  EXPECT_EQ(rig.latest()->cause(), SC::CAUSE_REPEATED_CLAMPING) << rig.latest()->detail();
  // Non-finite and malformed setpoints: each a bad-setpoint stop, re-armed after.
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<std::pair<std::string, std::function<void()>>> bad = {
      {"nan",
       [&] {
         send({nan, 20.0});
       }},
      {"inf",
       [&] {
         send({10.0, -inf});
       }},
      {"three_positions",
       [&] {
         send({10.0, 20.0, 30.0});
       }},
      {"one_position", [&] { send({10.0}); }},
      {"wrong_names",
       [&] {
         send({10.0, 20.0}, {"right_hip_flexion", "right_knee_flexion"});
       }},
      // A sender still in degrees (rehab-rig 0.1): 10 deg read as 10 rad is no joint angle. Without the check
      // the envelope would drive the hip to its soft limit at full speed until the repeated-clamping stop.
      {"degrees_on_the_wire",
       [&] {
         send_wire({10.0, 20.0});
       }},
      {"just_beyond_pi",
       [&] {
         send_wire({0.1, -3.1416});
       }},
  };
  for (const auto& [name, inject] : bad) {
    const auto r = rearm("rearm_before_" + name);
    ASSERT_EQ(r.first, 0) << name << ": " << r.second;
    stream(1.0, [](int) { return std::vector<double>{10.0, 20.0}; });
    ASSERT_EQ(rig.latest()->state(), SC::TRACKING) << name;
    inject();
    stream(0.5, [](int) { return std::vector<double>{50.0, 70.0}; });  // not followed after the stop
    ASSERT_TRUE(rig.wait_state(SC::STOPPED, 3s, "the bad-setpoint stop after " + name));
    EXPECT_EQ(rig.latest()->cause(), SC::CAUSE_BAD_SETPOINT) << name << ": " << rig.latest()->detail();
  }
  EnvelopeFigures f;
  expect_within_envelope(rig.safety(), rig.joints(), f);
  print("crafted setpoint streams", f);
  EXPECT_GT(f.command_velocity[1], 300.0) << "the steps used the envelope";
}

// The E-stop with no mapper and no sensor bridge: confirmed by the actuator, latched, released by rearm.
TEST(SafetyFault, EStopWithTheMapperDownIsLatchedAndConfirmed) {
  Rig rig(95, "estop");
  rig.actuator();
  ASSERT_TRUE(rig.wait_state(SC::HOLDING, 30s, "the active bridge"));
  const auto e = rig.cli("estop", {"estop", "--domain", rig.dom()});
  ASSERT_EQ(e.first, 0) << e.second << rig.children().logs();
  EXPECT_NE(e.second.find("E-stop latched: actuator_bridge"), std::string::npos) << e.second;
  ASSERT_TRUE(rig.wait_state(SC::STOPPED, 3s, "stopped"));
  EXPECT_TRUE(rig.latest()->estop_latched());
  EXPECT_EQ(rig.latest()->cause(), SC::CAUSE_ESTOP);
  // Still latched after a lifecycle round trip.
  const auto de =
      rig.cli("deactivate", {"lifecycle", "set", "actuator_bridge", "deactivate", "--domain", rig.dom()});
  ASSERT_EQ(de.first, 0) << de.second;
  const auto ac =
      rig.cli("activate", {"lifecycle", "set", "actuator_bridge", "activate", "--domain", rig.dom()});
  ASSERT_EQ(ac.first, 0) << ac.second;
  ASSERT_TRUE(rig.wait_state(SC::STOPPED, 3s, "stopped again after activation"));
  EXPECT_TRUE(rig.latest()->estop_latched());
  const auto r = rig.cli("rearm", {"rearm", "--domain", rig.dom()});
  ASSERT_EQ(r.first, 0) << r.second;
  ASSERT_TRUE(rig.wait_state(SC::HOLDING, 3s, "holding after the re-arm"));
  EXPECT_FALSE(rig.latest()->estop_latched());
  // Nothing to confirm: a wrong node name is reported, exit 1.
  const auto none =
      rig.cli("estop_none", {"estop", "--domain", rig.dom(), "--node", "no_such", "--timeout", "1"});
  EXPECT_EQ(none.first, 1);
  EXPECT_NE(none.second.find("'no_such' not seen"), std::string::npos) << none.second;
}

// `rehab rearm` confirms a bridge that appears after its broadcast went out, as `lifecycle set all` does for
// late nodes: it is sent the re-arm addressed to it and waited for. The early bridge is this test's
// participant speaking the bridge's side of the protocol (a safety message per 10 ms, its re-arm counter
// raised by a REARM for it), so that it can hold its confirmation until the real actuator bridge, started
// only once the broadcast has arrived, is up: the late bridge is always late, and always seen before the
// tool's watch ends.
TEST(SafetyFault, RearmConfirmsABridgeThatAppearsAfterTheBroadcast) {
  Rig rig(95, "late_rearm");
  Writer<Safety, rehab_msgs::msg::ActuatorSafetyPubSubType> early_writer(rig.participant(),
                                                                         topics::kActuatorSafety);
  std::mutex mutex;
  int commands_for_early = 0;  // REARMs the early bridge got (broadcast or addressed to it)
  Reader<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType> early_commands(
      rig.participant(), topics::kLifecycleCommand, [&](rehab_msgs::msg::LifecycleCommand&& c) {
        if (c.transition() != rehab_msgs::msg::LifecycleCommand_Constants::REARM) return;
        if (!c.node().empty() && c.node() != "early_bridge") return;
        std::lock_guard<std::mutex> lock(mutex);
        ++commands_for_early;
      });
  std::uint64_t early_seq = 0;
  std::uint64_t early_confirmed = 0;
  const auto publish_early = [&] {
    Safety m;
    m.header().frame_id("seq=" + std::to_string(early_seq));
    m.node("early_bridge");
    m.hardware_id("test");
    m.period(early_seq++);
    m.state(SC::STOPPED);
    m.state_name("stopped");
    m.cause_name("none");
    m.rearm_commands(early_confirmed);
    m.last_rearm_accepted(early_confirmed > 0);
    m.last_rearm_reason(early_confirmed > 0 ? "released" : "");
    ASSERT_TRUE(early_writer.write(m));
  };
  const auto real_seen = [&] {
    for (const Safety& m : rig.safety())
      if (m.node() == "actuator_bridge") return true;
    return false;
  };
  // Publishes the early bridge's state every 10 ms until `ready`, at most `timeout`.
  const auto publish_until = [&](const std::function<bool()>& ready, std::chrono::milliseconds timeout) {
    const auto end = SteadyClock::now() + timeout;
    while (SteadyClock::now() < end) {
      publish_early();
      if (ready()) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  };
  Child& rearm =
      rig.children().start("rearm", {kBin + "/rehab", "rearm", "--domain", rig.dom(), "--timeout", "20"});
  ASSERT_TRUE(publish_until(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return commands_for_early > 0;
      },
      20s))
      << "the broadcast re-arm\n"
      << rearm.log();
  EXPECT_EQ(rearm.log().find("actuator_bridge"), std::string::npos) << "no real bridge yet\n" << rearm.log();
  rig.actuator();  // the late bridge
  ASSERT_TRUE(publish_until(real_seen, 30s)) << "the late bridge\n" << rig.children().logs();
  early_confirmed =
      1;  // the early bridge confirms only now: the tool is still waiting when the late one shows
  ASSERT_TRUE(publish_until([&] { return rearm.poll().has_value(); }, 30s)) << rearm.log();
  const std::string out = rearm.log();
  std::printf("[ figures  ] rehab rearm with a late bridge: exit %d\n%s", *rearm.poll(), out.c_str());
  EXPECT_NE(out.find("actuator_bridge appeared after the re-arm was sent; sent it the re-arm"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("re-armed: early_bridge"), std::string::npos) << out;
  // The late bridge took it: its re-arm counter rose to 1, and the tool printed its answer (a fresh bridge
  // holding has nothing to release: re-armed or refused, as the bridge says; the exit status says which).
  std::uint64_t late_rearms = 0;
  bool late_accepted = false;
  for (const Safety& m : rig.safety())
    if (m.node() == "actuator_bridge") {
      late_rearms = m.rearm_commands();
      late_accepted = m.last_rearm_accepted();
    }
  EXPECT_EQ(late_rearms, 1u) << rig.children().logs();
  EXPECT_NE(out.find(late_accepted ? "re-armed: actuator_bridge" : "actuator_bridge refused"),
            std::string::npos)
      << out;
  EXPECT_EQ(*rearm.poll(), late_accepted ? 0 : 1) << out;
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(commands_for_early, 1) << "the early bridge got the broadcast only";
  }
}

}  // namespace
}  // namespace rehab::components
