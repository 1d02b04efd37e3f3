// The CiA 402 benchmark's figures from a CAN trace (tools/bench/cia402_sync.sh, docs/BENCHMARKS.md "CiA 402
// drives"): the trace is the reference drive's own pcap (rehab-drive-sim --protocol cia402 --trace), every
// frame stamped when the drive took it (or sent it), so the SYNC period is measured on the receiving side.
// Pure: no clock, no I/O besides read_can_pcap.
//
//   const std::vector<TracedFrame> frames = read_can_pcap("drive.pcap");      // InputError naming the file
//   const SyncJitter j = sync_jitter(frames, 0.01, t_from, t_to);             // |interval - period|
//   const auto lat = setpoint_to_rpdo(frames, setpoints, 0x202, 0.1);         // s, per matched setpoint
//   const auto stop = silence_to_stop(frames, 3, 0.01);                       // periods, or nullopt
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "latency_stats.hpp"

namespace rehab::bench {

struct TracedFrame {
  double t = 0;  // seconds since the epoch (the pcap's stamp, microseconds)
  std::uint32_t id = 0;
  std::uint8_t len = 0;
  std::uint8_t data[8] = {};
};

// A pcap of LINKTYPE_CAN_SOCKETCAN (227) with microsecond stamps, as can_trace.hpp writes it. Throws
// InputError naming the file and what is wrong (missing, not a pcap, another link type, a cut record).
std::vector<TracedFrame> read_can_pcap(const std::string& path);
// The same from the file's bytes (`what` names it in errors).
std::vector<TracedFrame> parse_can_pcap(const std::vector<std::uint8_t>& bytes, const std::string& what);

// The SYNC (COB-ID 0x080) intervals within [from, to]: jitter = |interval - period|, in microseconds.
struct SyncJitter {
  std::size_t syncs = 0;
  double interval_p50_us = 0, interval_min_us = 0, interval_max_us = 0;
  double jitter_p50_us = 0, jitter_p99_us = 0, jitter_max_us = 0;
};
// InputError when fewer than 3 SYNCs fall in the window (no figure from nothing) or period <= 0.
SyncJitter sync_jitter(const std::vector<TracedFrame>& frames, double period_s, double from, double to);

// A setpoint as the benchmark's probe received it: when, and the target it must become on the bus.
struct SetpointSeen {
  double t = 0;
  std::int32_t counts = 0;
};
// For each setpoint, the first RPDO1 with COB-ID `rpdo1_id` (controlword 0x000F, enable operation: the
// drive follows it; target position bytes 2..5 little-endian) whose target is within 1 count of the
// setpoint's, from 1 ms before the setpoint (the probe and the bridge read the same writer, either may be
// first) to `window_s` after. Latencies in microseconds (one already on the bus before the probe saw it
// counts 0); unmatched setpoints are left out (the soft start, the envelope's limits).
std::vector<double> setpoint_to_rpdo(const std::vector<TracedFrame>& frames,
                                     const std::vector<SetpointSeen>& setpoints, std::uint32_t rpdo1_id,
                                     double window_s);

// A silenced drive (node `node` stops sending: rehab-drive-sim --silence): from its last frame (TPDO
// 0x180/0x280 + node, heartbeat 0x700 + node) to the first RPDO1 (0x200 + any node) after it whose
// controlword is no longer enable operation (0x000F): the bridge's stop on the bus, in periods. nullopt when
// the node never went silent, the bridge was not following at the silence (the last RPDO1 before it not
// 0x000F: a stop that came first), or no stop followed.
struct SilenceStop {
  double last_frame_t = 0, stop_t = 0;
  std::uint16_t stop_controlword = 0;
  double periods = 0;
};
std::optional<SilenceStop> silence_to_stop(const std::vector<TracedFrame>& frames, std::uint8_t node,
                                           double period_s);

}  // namespace rehab::bench
