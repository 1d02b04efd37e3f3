// rehab-dds-pingpong: the floor a hop of the rig cannot beat. Two processes exchange the rig's setpoint
// message (sensor_msgs/JointState, two joints) over the rig's own participant profiles and stream QoS: `ping`
// writes one sample per period on rt/rehab/bench/ping, `echo` writes each back on rt/rehab/bench/pong, and
// ping takes half of each round trip (its own steady clock: no clock is shared between hosts) as the
// one-way latency of a hop. Used by tools/bench (docs/BENCHMARKS.md) for the cost of security and of
// crossing hosts, and as the raw hop of the pipeline latency.
// `pipeline` measures a real hop pair instead: it publishes a bundled walk's arm samples on
// rt/rehab/arm/joint_states (as the sensor bridge does) to a running rehab-mapper and times each until the
// mapper's setpoint of the same seq arrives back: two hops plus the mapper's own work, to hold against two
// raw hops of the same run.
// `actuator` measures the whole path to the leg: it streams the walk's arm as `pipeline` does, to a running
// rehab-mapper and rehab-actuator-bridge, and reads both the setpoints and rt/rehab/actuator/joint_states.
// The actuator state carries no setpoint seq (docs/TOPICS.md: its frame_id counts its own messages; its stamp
// is the bridge's wall clock when it is published), so a setpoint is matched to the first state stamped at or
// after the probe received that setpoint: the state of the first control period that could use it (the
// probe's reception stands in for the bridge's, both readers of the same writer on one computer). Per sample:
// arm published -> setpoint received (two hops and the mapper), setpoint received -> state published (the
// wait for the bridge's control tick, 100 Hz whatever the rate, and the step), state published -> state
// received (one hop), and end to end. One computer only: the stamps are wall-clock times of one clock.
//
//   rehab-dds-pingpong --role echo --domain 42 --timeout 60 &
//   rehab-dds-pingpong --role ping --domain 42 --count 2000 --rate 100 --json out/hop.json
//   rehab-mapper --domain 42 --model out/model.yaml &
//   rehab-dds-pingpong --role pipeline --domain 42 --count 2000 --rate 100 --json out/pipeline.json
//   rehab-actuator-bridge --domain 42 &
//   rehab-dds-pingpong --role actuator --domain 42 --count 2000 --rate 100 --json out/actuator.json
//
// In one process (docs/COMPONENTS.md "Composition"): `inprocess` is ping and echo on two participants of
// the probe's own process (Fast DDS's intra-process delivery, no transport): the raw in-process hop.
// `--shared-participant` puts both on one participant (what one participant per process would cost).
// `--compose-mapper MODEL` with `pipeline` runs the mapper component itself inside the probe's process (the
// same library object as rehab-mapper and rehab-rig, its own Node and participant "rehab/mapper"), so the
// pipeline's two hops are in-process, as in a composed rig:
//   rehab-dds-pingpong --role inprocess --domain 42 --count 2000 --rate 100 --json out/inprocess.json
//   rehab-dds-pingpong --role pipeline --compose-mapper out/model.yaml --domain 42 --json out/composed.json
//
// Exit codes: 0 done; 2 bad usage; 3 DDS error; 4 no peer matched within --wait (nothing measured).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "dds_cli.hpp"
#include "latency_stats.hpp"
#include "mapper_component.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/io/load.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rc = rehab::components;
using rehab::cli::SteadyClock;
using JointState = sensor_msgs::msg::JointState;
using Writer = rc::Writer<JointState, sensor_msgs::msg::JointStatePubSubType>;
using Reader = rc::Reader<JointState, sensor_msgs::msg::JointStatePubSubType>;

namespace {

const rc::TopicSpec& kPing = rc::bench_topics::kPing;
const rc::TopicSpec& kPong = rc::bench_topics::kPong;

struct Options {
  rehab::cli::DdsOptions dds;
  std::string role;
  int count = 1000;
  int warmup = 50;
  double rate_hz = 100.0;
  double wait_s = 20.0;
  double timeout_s = 120.0;
  std::string json_path;
  std::string label;
  std::string walk = std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_008.bvh";
  std::string compose_mapper;       // pipeline: a model file; the mapper component runs in this process
  bool shared_participant = false;  // inprocess: ping and echo on one participant
};

// The mapper component on a Node of this process (its own participant), run on a thread of its own until
// this object goes: what rehab-rig runs, beside the probe.
class ComposedMapper final {
 public:
  explicit ComposedMapper(const Options& o) {
    const rc::ComponentEntry entry = rc::mapper_component();
    rc::NodeCommandLine cmd;
    cmd.params_file = rc::config_path("mapper.params.yaml");
    cmd.overrides = {"model.file=" + o.compose_mapper,
                     "dds.participant_profile=" + o.dds.participant_profile};
    cmd.domain = o.dds.domain;
    rc::Params params = rc::node_params(entry.spec, cmd);
    rc::Node::Options opt = rc::node_options(entry.spec, cmd, params);
    opt.handle_signals = false;  // the probe's StopOnSignal takes them
    node_ = std::make_unique<rc::Node>(opt);
    component_ = entry.factory(*node_, params);
    params.check_all_declared();
    thread_ = std::thread([this] { exit_code_ = node_->run(*component_); });
  }
  ~ComposedMapper() {
    node_->request(rehab::components::Transition::kShutdown, "probe done");
    thread_.join();
    component_.reset();
    node_.reset();
  }
  ComposedMapper(const ComposedMapper&) = delete;
  ComposedMapper& operator=(const ComposedMapper&) = delete;

 private:
  std::unique_ptr<rc::Node> node_;
  std::unique_ptr<rc::Component> component_;
  std::thread thread_;
  int exit_code_ = 0;
};

bool wait_matched(const Writer& w, const Reader& r, double seconds, const rehab::cli::StopOnSignal& stop) {
  const auto until = rehab::cli::deadline(seconds);
  while (SteadyClock::now() < until && !stop.stopped()) {
    if (w.matched() > 0 && r.matched() > 0) return true;
    rehab::cli::sleep_a_bit();
  }
  return w.matched() > 0 && r.matched() > 0;
}

// The echo's writer and reader on `participant`: beside the ping in one process (inprocess), on a participant
// of its own or on the ping's (--shared-participant).
struct Echo {
  explicit Echo(rc::Participant& participant)
      : pong(participant, kPong), ping(participant, kPing, [this](JointState&& m) {
          if (!pong.write(m)) failures.fetch_add(1);
        }) {}
  Writer pong;
  std::atomic<std::uint64_t> failures{0};
  Reader ping;
};

int run_echo(const Options& o) {
  rehab::cli::StopOnSignal stop;
  rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(), "rehab/bench/echo");
  Writer pong(participant, kPong);
  std::atomic<std::uint64_t> failures{0};
  Reader ping(participant, kPing, [&](JointState&& m) {
    if (!pong.write(m)) failures.fetch_add(1);
  });
  const auto until = rehab::cli::deadline(o.timeout_s);
  while (SteadyClock::now() < until && !stop.stopped())
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::cerr << "rehab-dds-pingpong echo: " << ping.received() << " echoed, " << failures.load()
            << " writes refused\n";
  return failures.load() == 0 ? 0 : 3;
}

// Writes samples 0 .. total-1 on `out`, one per period of o.rate_hz, each filled by `fill(msg, i)` with
// frame_id seq=i; `at_send(i)` right before its write. Returns the writes Fast DDS refused.
std::uint64_t stream(const Options& o, Writer& out, int total, const rehab::cli::StopOnSignal& stop,
                     const std::function<void(JointState&, int)>& fill,
                     const std::function<void(int)>& at_send) {
  JointState msg;
  const auto period =
      std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz));
  auto next = SteadyClock::now();
  std::uint64_t refused = 0;
  for (int i = 0; i < total && !stop.stopped(); ++i) {
    std::this_thread::sleep_until(next);
    next += period;
    fill(msg, i);
    msg.header().frame_id(rc::seq_frame_id(static_cast<std::uint64_t>(i)));
    at_send(i);
    if (!out.write(msg)) ++refused;
  }
  return refused;
}

// The measuring side of both kinds: `out_spec` written once per period with seq = 0, 1, ...; `in_spec`'s
// sample of the same seq closes that sample's round trip. `fill(msg, i)` sets sample i's content.
// `shared`: the participant to measure on (inprocess --shared-participant); null: one of its own.
int measure(const Options& o, const rc::TopicSpec& out_spec, const rc::TopicSpec& in_spec, const char* peer,
            double latency_share, const std::function<void(JointState&, int)>& fill,
            rc::Participant* shared = nullptr) {
  rehab::cli::StopOnSignal stop;
  std::unique_ptr<rc::Participant> own;
  if (shared == nullptr)
    own = std::make_unique<rc::Participant>(o.dds.domain, o.dds.participant_profile, o.dds.settings(),
                                            "rehab/bench/ping");
  rc::Participant& participant = shared != nullptr ? *shared : *own;
  const int total = o.warmup + o.count;
  std::vector<SteadyClock::time_point> sent_at(static_cast<std::size_t>(total));
  std::vector<double> latencies_us;
  latencies_us.reserve(static_cast<std::size_t>(o.count));
  std::mutex mutex;
  std::atomic<int> answered{0};
  Writer out(participant, out_spec);
  Reader in(participant, in_spec, [&](JointState&& m) {
    const auto now = SteadyClock::now();
    const auto seq = rc::parse_seq_frame_id(m.header().frame_id());
    if (!seq || *seq >= static_cast<std::uint64_t>(total)) return;
    answered.fetch_add(1);
    if (*seq < static_cast<std::uint64_t>(o.warmup)) return;
    const double us = std::chrono::duration<double, std::micro>(now - sent_at[*seq]).count();
    std::lock_guard<std::mutex> lock(mutex);
    latencies_us.push_back(us * latency_share);
  });
  if (!wait_matched(out, in, o.wait_s, stop)) {
    std::cerr << "rehab-dds-pingpong: no " << peer << " matched on domain " << o.dds.domain << " within "
              << o.wait_s << " s (is it running with the same domain and profile?)\n";
    return 4;
  }
  const std::uint64_t refused = stream(
      o, out, total, stop, fill, [&](int i) { sent_at[static_cast<std::size_t>(i)] = SteadyClock::now(); });
  const auto until = rehab::cli::deadline(2.0);  // the last answers, repaired or not
  while (answered.load() < total && SteadyClock::now() < until && !stop.stopped()) rehab::cli::sleep_a_bit();
  std::vector<double> measured;
  {
    std::lock_guard<std::mutex> lock(mutex);
    measured = latencies_us;
  }
  const rehab::bench::LatencySummary s =
      rehab::bench::summarize_latencies(measured, static_cast<std::uint64_t>(o.count));
  std::cout.setf(std::ios::fixed);
  std::cout.precision(1);
  std::cout << (o.label.empty() ? o.role : o.label) << ": "
            << (latency_share < 1.0 ? "one-way" : "round trip") << " us p50 " << s.p50_us << "  p90 "
            << s.p90_us << "  p99 " << s.p99_us << "  p99.9 " << s.p999_us << "  max " << s.max_us << "  ("
            << s.received << "/" << s.sent << " at " << o.rate_hz << " Hz, late " << s.late << ", lost "
            << s.lost << ", refused " << refused << ")\n";
  if (!o.json_path.empty()) {
    std::ofstream f(o.json_path);
    f << "{\"label\":\"" << o.label << "\",\"role\":\"" << o.role << "\",\"rate_hz\":" << o.rate_hz
      << ",\"profile\":\"" << o.dds.participant_profile
      << "\",\"secure\":" << (o.dds.secure_dir.empty() ? "false" : "true") << ",\""
      << (latency_share < 1.0 ? "one_way" : "round_trip") << "\":" << rehab::bench::to_json(s) << "}\n";
    if (!f) {
      std::cerr << "rehab-dds-pingpong: cannot write " << o.json_path << "\n";
      return 2;
    }
  }
  return refused == 0 ? 0 : 3;
}

int run_ping(const Options& o, rc::Participant* shared = nullptr) {
  return measure(
      o, kPing, kPong, "echo (--role echo)", 0.5,
      [](JointState& msg, int i) {
        if (msg.name().empty()) {
          msg.name({"left_hip", "left_knee"});
          msg.position({0.2, 0.3});
          msg.velocity({0.0, 0.0});
        }
        msg.position()[0] = 0.2 + 1e-5 * i;
      },
      shared);
}

// Sample i of the walk's arm as the sensor bridge streams it (names, trial-time stamps), looped as long as
// needed.
void fill_arm(const rehab::Trial& walk, JointState& msg, int i) {
  const double lap_s = walk.duration_s() + 1.0 / walk.rate_hz;
  const std::size_t k = static_cast<std::size_t>(i) % walk.size();
  const double t = walk.time_s[k] + lap_s * static_cast<double>(static_cast<std::size_t>(i) / walk.size());
  msg.name({"right_shoulder_flexion", "right_elbow_flexion"});
  msg.position({rc::deg_to_wire(walk.angle(rehab::Channel::kShoulder)[k]),
                rc::deg_to_wire(walk.angle(rehab::Channel::kElbow)[k])});
  if (const auto stamp = rc::to_stamp(t)) msg.header().stamp(*stamp);
}

int run_inprocess(const Options& o) {
  if (o.shared_participant) {
    rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(),
                                "rehab/bench/ping");
    const Echo echo(participant);
    return run_ping(o, &participant);
  }
  rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(), "rehab/bench/echo");
  const Echo echo(participant);
  return run_ping(o);
}

int run_pipeline(const Options& o) {
  const rehab::Trial walk = rehab::io::load_trial(o.walk, rehab::io::LoadOptions{});
  std::unique_ptr<ComposedMapper> mapper;
  if (!o.compose_mapper.empty()) mapper = std::make_unique<ComposedMapper>(o);
  return measure(o, rc::topics::kArmJointStates, rc::topics::kLegSetpoints, "rehab-mapper", 1.0,
                 [&](JointState& msg, int i) { fill_arm(walk, msg, i); });
}

double wall_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The path arm -> mapper -> actuator bridge -> actuator state, per hop (see the banner).
int run_actuator(const Options& o) {
  const rehab::Trial walk = rehab::io::load_trial(o.walk, rehab::io::LoadOptions{});
  rehab::cli::StopOnSignal stop;
  rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(), "rehab/bench/ping");
  const int total = o.warmup + o.count;
  const double never = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> sent_us(static_cast<std::size_t>(total), never), setpoint_us(sent_us);
  std::vector<std::pair<double, double>> states;  // (stamp, received), wall-clock microseconds
  std::mutex mutex;
  Writer arm(participant, rc::topics::kArmJointStates);
  Reader setpoints(participant, rc::topics::kLegSetpoints, [&](JointState&& m) {
    const double now = wall_us();
    const auto seq = rc::parse_seq_frame_id(m.header().frame_id());
    if (!seq || *seq >= static_cast<std::uint64_t>(total)) return;
    std::lock_guard<std::mutex> lock(mutex);
    if (std::isnan(setpoint_us[*seq])) setpoint_us[*seq] = now;
  });
  Reader state(participant, rc::topics::kActuatorJointStates, [&](JointState&& m) {
    const double now = wall_us();
    std::lock_guard<std::mutex> lock(mutex);
    states.emplace_back(1e6 * rc::to_seconds(m.header().stamp()), now);
  });
  const auto until = rehab::cli::deadline(o.wait_s);
  while (SteadyClock::now() < until && !stop.stopped() &&
         (arm.matched() == 0 || setpoints.matched() == 0 || state.matched() == 0))
    rehab::cli::sleep_a_bit();
  if (arm.matched() == 0 || setpoints.matched() == 0 || state.matched() == 0) {
    std::cerr << "rehab-dds-pingpong: no rehab-mapper and rehab-actuator-bridge matched on domain "
              << o.dds.domain << " within " << o.wait_s << " s (are both running with the same domain?)\n";
    return 4;
  }
  const std::uint64_t refused = stream(
      o, arm, total, stop, [&](JointState& msg, int i) { fill_arm(walk, msg, i); },
      [&](int i) {
        std::lock_guard<std::mutex> lock(mutex);
        sent_us[static_cast<std::size_t>(i)] = wall_us();
      });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last setpoints and control periods
  std::vector<double> to_setpoint, to_state, state_hop, end_to_end;
  {
    std::lock_guard<std::mutex> lock(mutex);
    std::sort(states.begin(), states.end());
    for (std::size_t i = static_cast<std::size_t>(o.warmup); i < sent_us.size(); ++i) {
      if (std::isnan(setpoint_us[i])) continue;  // lost before the bridge: lost on every later hop too
      to_setpoint.push_back(setpoint_us[i] - sent_us[i]);
      const auto s = std::lower_bound(states.begin(), states.end(), std::make_pair(setpoint_us[i], -1e300));
      if (s == states.end()) continue;
      to_state.push_back(std::max(0.0, s->first - setpoint_us[i]));
      state_hop.push_back(std::max(0.0, s->second - s->first));
      end_to_end.push_back(s->second - sent_us[i]);
    }
  }
  const auto n = static_cast<std::uint64_t>(o.count);
  const std::pair<const char*, rehab::bench::LatencySummary> parts[] = {
      {"arm_to_setpoint", rehab::bench::summarize_latencies(to_setpoint, n)},
      {"setpoint_to_state", rehab::bench::summarize_latencies(to_state, n)},
      {"state_hop", rehab::bench::summarize_latencies(state_hop, n)},
      {"end_to_end", rehab::bench::summarize_latencies(end_to_end, n)}};
  std::cout.setf(std::ios::fixed);
  std::cout.precision(1);
  for (const auto& [name, s] : parts)
    std::cout << (o.label.empty() ? o.role : o.label) << " " << name << ": us p50 " << s.p50_us << "  p90 "
              << s.p90_us << "  p99 " << s.p99_us << "  p99.9 " << s.p999_us << "  max " << s.max_us << "  ("
              << s.received << "/" << s.sent << " at " << o.rate_hz << " Hz, late " << s.late << ", too late "
              << s.too_late << ", lost " << s.lost << ")\n";
  if (!o.json_path.empty()) {
    std::ofstream f(o.json_path);
    f << "{\"label\":\"" << o.label << "\",\"role\":\"actuator\",\"rate_hz\":" << o.rate_hz
      << ",\"profile\":\"" << o.dds.participant_profile << "\",\"states\":" << states.size();
    for (const auto& [name, s] : parts) f << ",\"" << name << "\":" << rehab::bench::to_json(s);
    f << "}\n";
    if (!f) {
      std::cerr << "rehab-dds-pingpong: cannot write " << o.json_path << "\n";
      return 2;
    }
  }
  return refused == 0 ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "rehab-dds-pingpong: one-way latency of a DDS hop with the rig's profiles (docs/BENCHMARKS.md)"};
  Options o;
  o.dds.identity = "bench";  // with --secure: the keys' benchmark identity (its own topics only)
  o.dds.add_to(app);
  app.add_option("--role", o.role,
                 "echo (answers), ping (measures a raw hop), inprocess (a raw hop within this process), "
                 "pipeline (via rehab-mapper, or --compose-mapper) or actuator (via rehab-mapper and "
                 "rehab-actuator-bridge)")
      ->required()
      ->check(CLI::IsMember({"echo", "ping", "inprocess", "pipeline", "actuator"}));
  app.add_option("--compose-mapper", o.compose_mapper,
                 "pipeline: run the mapper component in this process with this model file")
      ->check(CLI::ExistingFile);
  app.add_option("--walk", o.walk, "pipeline: the walk whose arm is streamed")->check(CLI::ExistingFile);
  app.add_option("--count", o.count, "ping: measured samples")->check(CLI::Range(1, 10000000));
  app.add_option("--warmup", o.warmup, "ping: samples sent first and not measured")
      ->check(CLI::Range(0, 100000));
  app.add_option("--rate", o.rate_hz, "ping: samples per second")->check(CLI::Range(1.0, 100000.0));
  app.add_option("--wait", o.wait_s, "ping: seconds to wait for the echo to match")
      ->check(CLI::Range(0.1, 600.0));
  app.add_option("--timeout", o.timeout_s, "echo: seconds before it stops by itself")
      ->check(CLI::Range(0.1, 86400.0));
  app.add_option("--json", o.json_path, "ping: write the figures as JSON to this file");
  app.add_option("--label", o.label, "ping: the name of this measurement in the output");
  app.add_flag("--shared-participant", o.shared_participant,
               "inprocess: ping and echo on one participant (default: one each)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    rc::load_profiles(o.dds.qos_profiles);
    if (o.role == "echo") return run_echo(o);
    if (o.role == "actuator") return run_actuator(o);
    if (o.role == "inprocess") return run_inprocess(o);
    if (!o.compose_mapper.empty() && o.role != "pipeline") {
      std::cerr << "rehab-dds-pingpong: --compose-mapper is for --role pipeline only\n";
      return 2;
    }
    return o.role == "ping" ? run_ping(o) : run_pipeline(o);
  } catch (const rc::DdsError& e) {
    std::cerr << "rehab-dds-pingpong: DDS error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {  // a walk that cannot be loaded (names the file)
    std::cerr << "rehab-dds-pingpong: " << e.what() << "\n";
    return 2;
  }
}
