// rehab-bench-cia402: the CiA 402 drives' benchmark (tools/bench/cia402_sync.sh, docs/BENCHMARKS.md "CiA 402
// drives"), two roles:
//   setpoints  streams leg setpoints to rehab-actuator-bridge (a slow ramp from hip 10, knee 30 deg at
//              --ramp-deg-s, 0.1 by default: inside every envelope limit, so the bridge's command is the
//              setpoint and its RPDO1 target is the setpoint in counts) and logs when its own reader of the
//              same topic took each one (the bridge reads the same writer on this computer) with the hip
//              target in counts;
//   analyze    from the reference drive's pcap trace (rehab-drive-sim --trace: stamps taken when the drive
//              took each frame) and that log: the SYNC period's jitter, setpoint -> RPDO1 on the bus, and
//              with --silence-node the stop after a silenced drive, in control periods; one JSON object.
//
//   rehab-bench-cia402 setpoints --domain 47 --rate 100 --seconds 20 --drives drives.yaml --log sp.csv
//   rehab-bench-cia402 analyze --trace drive.pcap --setpoints sp.csv --drives drives.yaml --rate 100
//       --skip-s 3 --json out/bench/cia402-100.json [--silence-node 3]
//
// Exit codes: 0 done; 2 bad input (names the file or option); 3 DDS error; 4 the bridge never matched.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "cia402_trace_stats.hpp"
#include "dds_cli.hpp"
#include "latency_stats.hpp"
#include "rehab/cia402/drive_config.hpp"
#include "rehab/cia402/units.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/core/error.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rc = rehab::components;
using JointState = sensor_msgs::msg::JointState;
using Writer = rc::Writer<JointState, sensor_msgs::msg::JointStatePubSubType>;
using Reader = rc::Reader<JointState, sensor_msgs::msg::JointStatePubSubType>;

namespace {

double wall_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// The ramp (degrees) at time t, from hip 10, knee 30 deg at `deg_s`: slow, so that a setpoint that comes a
// period late or two in one period (DDS on a loaded machine) stays within the envelope's acceleration and
// jerk and the envelope passes it unchanged. The jerk of a setpoint missing for a period is about
// deg_s / h^2: at 1 kHz 0.1 deg/s is 1e5 deg/s^3 and alternating arrivals (0, 2, 0, 2 a period) went past
// the hip's 5e5, so cia402_sync.sh gives 0.01 there (3.6 counts a period, still one target per setpoint
// within the 1-count match) and 0.1 at 100 Hz (364 counts a period).
std::array<double, 2> ramp_deg(double t, double deg_s) { return {10.0 + deg_s * t, 30.0 + deg_s * t}; }

struct SetpointOptions {
  rehab::cli::DdsOptions dds;
  double rate_hz = 100.0, seconds = 20.0, wait_s = 30.0, ramp_deg_s = 0.1;
  std::string drives_file, log_path, side = "left";
};

int run_setpoints(const SetpointOptions& o) {
  const rehab::cia402::DriveSet drives = rehab::cia402::load_drive_config(o.drives_file);
  std::ofstream log(o.log_path);
  rehab::require(static_cast<bool>(log), "--log '" + o.log_path + "': cannot write");
  rehab::cli::StopOnSignal stop;
  rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(),
                              "rehab/bench/cia402");
  struct Seen {
    double t;
    double hip_rad;
  };
  std::vector<Seen> seen;
  seen.reserve(static_cast<std::size_t>(o.rate_hz * o.seconds) + 16);
  std::mutex mutex;
  Writer out(participant, rc::topics::kLegSetpoints);
  Reader probe(participant, rc::topics::kLegSetpoints, [&](JointState&& m) {
    const double t = wall_s();
    if (m.position().size() != 2) return;
    std::lock_guard<std::mutex> lock(mutex);
    seen.push_back({t, m.position()[0]});
  });
  // The bridge's setpoint reader and our own probe.
  const auto until = rehab::cli::deadline(o.wait_s);
  while (rehab::cli::SteadyClock::now() < until && !stop.stopped() &&
         (out.matched() < 2 || probe.matched() < 1))
    rehab::cli::sleep_a_bit();
  if (out.matched() < 2) {
    std::cerr << "rehab-bench-cia402: no rehab-actuator-bridge matched on domain " << o.dds.domain
              << " within " << o.wait_s << " s\n";
    return 4;
  }
  const std::vector<std::string> names = {o.side + "_hip_flexion", o.side + "_knee_flexion"};
  const auto period = std::chrono::duration_cast<rehab::cli::SteadyClock::duration>(
      std::chrono::duration<double>(1.0 / o.rate_hz));
  auto next = rehab::cli::SteadyClock::now();
  const auto total = static_cast<std::uint64_t>(std::llround(o.rate_hz * o.seconds));
  std::uint64_t refused = 0;
  for (std::uint64_t i = 0; i < total && !stop.stopped(); ++i) {
    const auto deg = ramp_deg(static_cast<double>(i) / o.rate_hz, o.ramp_deg_s);
    JointState m;
    const auto stamp = rc::to_stamp(static_cast<double>(i) / o.rate_hz);
    if (stamp) m.header().stamp(*stamp);
    m.header().frame_id(rc::seq_frame_id(i));
    m.name(names);
    m.position({rc::deg_to_wire(deg[0]), rc::deg_to_wire(deg[1])});
    if (!out.write(m)) ++refused;
    next += period;
    std::this_thread::sleep_until(next);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::lock_guard<std::mutex> lock(mutex);
  log.setf(std::ios::fixed);
  log << "# wall_s,hip_rad,hip_counts (rehab-bench-cia402 setpoints: when the probe took each setpoint)\n";
  for (const Seen& s : seen) {
    const auto counts = rehab::cia402::degrees_to_counts(drives.joints[0].units, rc::wire_to_deg(s.hip_rad));
    if (!counts) continue;
    log.precision(6);
    log << s.t << ",";
    log.precision(12);
    log << s.hip_rad << "," << *counts << "\n";
  }
  std::cout << "rehab-bench-cia402 setpoints: " << total << " sent at " << o.rate_hz << " Hz, " << seen.size()
            << " seen by the probe, " << refused << " refused\n";
  return refused == 0 && log ? 0 : 3;
}

struct AnalyzeOptions {
  std::string trace, setpoints, drives_file, json_path;
  double rate_hz = 100.0, skip_s = 3.0;
  int silence_node = 0;
};

std::vector<rehab::bench::SetpointSeen> read_setpoint_log(const std::string& path) {
  std::ifstream in(path);
  rehab::require(static_cast<bool>(in), "--setpoints '" + path + "': cannot read");
  std::vector<rehab::bench::SetpointSeen> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t = 0, rad = 0;
    long long counts = 0;
    char c1 = 0, c2 = 0;
    fields >> t >> c1 >> rad >> c2 >> counts;
    rehab::require(
        fields && c1 == ',' && c2 == ',' && std::isfinite(t),
        "--setpoints '" + path + "' line " + std::to_string(number) + ": expected wall_s,hip_rad,hip_counts");
    out.push_back({t, static_cast<std::int32_t>(counts)});
  }
  rehab::require(!out.empty(), "--setpoints '" + path + "': no setpoint in it (did the probe see any?)");
  return out;
}

int run_analyze(const AnalyzeOptions& o) {
  const rehab::cia402::DriveSet drives = rehab::cia402::load_drive_config(o.drives_file);
  const std::vector<rehab::bench::TracedFrame> frames = rehab::bench::read_can_pcap(o.trace);
  const std::vector<rehab::bench::SetpointSeen> setpoints = read_setpoint_log(o.setpoints);
  const double period = 1.0 / o.rate_hz;
  // The steady state: from skip_s after the first setpoint (the soft start) to the last.
  const double from = setpoints.front().t + o.skip_s, to = setpoints.back().t;
  rehab::require(to > from, "--skip-s " + std::to_string(o.skip_s) + " leaves nothing of the " +
                                std::to_string(setpoints.back().t - setpoints.front().t) + " s of setpoints");
  const rehab::bench::SyncJitter j = rehab::bench::sync_jitter(frames, period, from, to);
  std::vector<rehab::bench::SetpointSeen> steady;
  for (const auto& s : setpoints)
    if (s.t >= from) steady.push_back(s);
  const std::uint32_t rpdo1 = 0x200u + drives.joints[0].node_id;
  const std::vector<double> latency = rehab::bench::setpoint_to_rpdo(frames, steady, rpdo1, 0.2);
  const rehab::bench::LatencySummary l = rehab::bench::summarize_latencies(latency, steady.size());
  std::ostringstream json;
  json.setf(std::ios::fixed);
  json.precision(1);
  json << "{\"rate_hz\":" << o.rate_hz << ",\"window_s\":" << (to - from) << ",\"syncs\":" << j.syncs
       << ",\"sync_interval_p50_us\":" << j.interval_p50_us
       << ",\"sync_interval_min_us\":" << j.interval_min_us
       << ",\"sync_interval_max_us\":" << j.interval_max_us << ",\"sync_jitter_p50_us\":" << j.jitter_p50_us
       << ",\"sync_jitter_p99_us\":" << j.jitter_p99_us << ",\"sync_jitter_max_us\":" << j.jitter_max_us
       << ",\"setpoint_to_rpdo\":" << rehab::bench::to_json(l);
  std::cout << "rehab-bench-cia402 analyze (" << o.rate_hz << " Hz): " << j.syncs << " SYNCs, jitter p50 "
            << j.jitter_p50_us << " us p99 " << j.jitter_p99_us << " us max " << j.jitter_max_us
            << " us; setpoint -> RPDO1 p50 " << l.p50_us << " us p99 " << l.p99_us << " us (" << l.received
            << "/" << l.sent << " matched)\n";
  if (o.silence_node > 0) {
    const auto stop =
        rehab::bench::silence_to_stop(frames, static_cast<std::uint8_t>(o.silence_node), period);
    if (stop) {
      json << ",\"silence_node\":" << o.silence_node
           << ",\"silence_to_stop_ms\":" << (stop->stop_t - stop->last_frame_t) * 1e3
           << ",\"silence_to_stop_periods\":" << stop->periods
           << ",\"stop_controlword\":" << stop->stop_controlword;
      std::cout << "  node " << o.silence_node << " silent -> stop (controlword 0x" << std::hex
                << stop->stop_controlword << std::dec << ") after " << stop->periods << " periods\n";
    } else {
      json << ",\"silence_node\":" << o.silence_node << ",\"silence_to_stop_periods\":null";
      std::cout
          << "  node " << o.silence_node
          << ": no silence, no stop after it, or the bridge not following at the silence, in the trace\n";
    }
  }
  json << "}\n";
  if (!o.json_path.empty()) {
    std::ofstream f(o.json_path);
    f << json.str();
    rehab::require(static_cast<bool>(f), "--json '" + o.json_path + "': cannot write");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "rehab-bench-cia402: the CiA 402 drives' SYNC jitter, setpoint -> RPDO latency and stop on a "
      "silent drive (docs/BENCHMARKS.md)"};
  app.require_subcommand(1);
  SetpointOptions sp;
  sp.dds.identity = "bench";
  CLI::App* setpoints = app.add_subcommand("setpoints", "stream the swing to rehab-actuator-bridge, log it");
  sp.dds.add_to(*setpoints);
  setpoints->add_option("--rate", sp.rate_hz, "setpoints per second")->check(CLI::Range(1.0, 10000.0));
  setpoints->add_option("--seconds", sp.seconds, "how long")->check(CLI::Range(0.1, 3600.0));
  setpoints->add_option("--ramp-deg-s", sp.ramp_deg_s, "the ramp's speed (deg/s)")
      ->check(CLI::Range(0.0, 10.0));
  setpoints->add_option("--wait", sp.wait_s, "seconds to wait for the bridge")->check(CLI::Range(0.1, 600.0));
  setpoints->add_option("--drives", sp.drives_file, "drives.yaml (the hip's units)")->required();
  setpoints->add_option("--log", sp.log_path, "CSV: wall_s,hip_rad,hip_counts per setpoint seen")->required();
  setpoints->add_option("--side", sp.side, "left or right: the leg's joint names")
      ->check(CLI::IsMember({"left", "right"}));
  AnalyzeOptions an;
  CLI::App* analyze = app.add_subcommand("analyze", "the figures from the drive's pcap and the setpoint log");
  analyze->add_option("--trace", an.trace, "the drive's pcap (rehab-drive-sim --trace)")->required();
  analyze->add_option("--setpoints", an.setpoints, "the setpoints role's --log")->required();
  analyze->add_option("--drives", an.drives_file, "drives.yaml (node ids)")->required();
  analyze->add_option("--rate", an.rate_hz, "the bridge's control.rate_hz")->check(CLI::Range(1.0, 10000.0));
  analyze->add_option("--skip-s", an.skip_s, "seconds after the first setpoint left out (soft start)")
      ->check(CLI::Range(0.0, 3600.0));
  analyze->add_option("--silence-node", an.silence_node, "the node rehab-drive-sim --silence made silent")
      ->check(CLI::Range(1, 127));
  analyze->add_option("--json", an.json_path, "write the figures here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (setpoints->parsed()) {
      rc::load_profiles(sp.dds.qos_profiles);
      return run_setpoints(sp);
    }
    return run_analyze(an);
  } catch (const rc::DdsError& e) {
    std::cerr << "rehab-bench-cia402: DDS error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "rehab-bench-cia402: " << e.what() << "\n";
    return 2;
  }
}
