#include "cia402_trace_stats.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include "rehab/core/error.hpp"

namespace rehab::bench {
namespace {

constexpr std::size_t kGlobalHeaderBytes = 24;
constexpr std::size_t kRecordHeaderBytes = 16;
constexpr std::size_t kSocketcanFrameBytes = 16;
constexpr std::uint32_t kLinktypeCanSocketcan = 227;
constexpr std::uint32_t kSyncId = 0x080;
constexpr std::uint16_t kEnableOperation = 0x000F;

std::uint32_t le32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return std::uint32_t{b[at]} | std::uint32_t{b[at + 1]} << 8 | std::uint32_t{b[at + 2]} << 16 |
         std::uint32_t{b[at + 3]} << 24;
}

std::uint16_t controlword(const TracedFrame& f) {
  return static_cast<std::uint16_t>(f.data[0] | f.data[1] << 8);
}

std::int32_t target_counts(const TracedFrame& f) {
  return static_cast<std::int32_t>(std::uint32_t{f.data[2]} | std::uint32_t{f.data[3]} << 8 |
                                   std::uint32_t{f.data[4]} << 16 | std::uint32_t{f.data[5]} << 24);
}

}  // namespace

std::vector<TracedFrame> parse_can_pcap(const std::vector<std::uint8_t>& b, const std::string& what) {
  require(b.size() >= kGlobalHeaderBytes,
          what + ": " + std::to_string(b.size()) + " bytes, shorter than a pcap's 24-byte header");
  require(le32(b, 0) == 0xA1B2C3D4u,
          what + ": not a little-endian microsecond pcap (magic is not D4 C3 B2 A1)");
  require(le32(b, 20) == kLinktypeCanSocketcan,
          what + ": link type " + std::to_string(le32(b, 20)) + ", not LINKTYPE_CAN_SOCKETCAN (227)");
  std::vector<TracedFrame> out;
  std::size_t at = kGlobalHeaderBytes;
  while (at < b.size()) {
    require(b.size() - at >= kRecordHeaderBytes,
            what + ": record at byte " + std::to_string(at) + " is cut short (header)");
    const std::uint32_t captured = le32(b, at + 8);
    require(captured == kSocketcanFrameBytes, what + ": record at byte " + std::to_string(at) + " holds " +
                                                  std::to_string(captured) +
                                                  " bytes, not a 16-byte SocketCAN frame");
    require(b.size() - at - kRecordHeaderBytes >= captured,
            what + ": record at byte " + std::to_string(at) + " is cut short (frame)");
    TracedFrame f;
    f.t = le32(b, at) + le32(b, at + 4) * 1e-6;
    const std::size_t frame = at + kRecordHeaderBytes;
    // SocketCAN header: can_id in network byte order (flags in the top 3 bits), len, 3 reserved, 8 data.
    f.id = (std::uint32_t{b[frame]} << 24 | std::uint32_t{b[frame + 1]} << 16 |
            std::uint32_t{b[frame + 2]} << 8 | std::uint32_t{b[frame + 3]}) &
           0x1FFFFFFFu;
    f.len = b[frame + 4];
    require(f.len <= 8, what + ": record at byte " + std::to_string(at) + ": frame length " +
                            std::to_string(f.len) + " above 8");
    for (std::size_t k = 0; k < 8; ++k) f.data[k] = b[frame + 8 + k];
    out.push_back(f);
    at += kRecordHeaderBytes + captured;
  }
  return out;
}

std::vector<TracedFrame> read_can_pcap(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  require(static_cast<bool>(in), "CAN trace '" + path + "': cannot read");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  return parse_can_pcap(bytes, "CAN trace '" + path + "'");
}

SyncJitter sync_jitter(const std::vector<TracedFrame>& frames, double period_s, double from, double to) {
  require(std::isfinite(period_s) && period_s > 0, "SYNC jitter: the period must be > 0");
  std::vector<double> syncs;
  for (const TracedFrame& f : frames)
    if (f.id == kSyncId && f.len == 0 && f.t >= from && f.t <= to) syncs.push_back(f.t);
  require(syncs.size() >= 3, "SYNC jitter: " + std::to_string(syncs.size()) +
                                 " SYNCs (0x080) in the window, fewer than 3: is the bridge running?");
  std::sort(syncs.begin(), syncs.end());
  std::vector<double> intervals, jitter;
  for (std::size_t k = 1; k < syncs.size(); ++k) {
    const double us = (syncs[k] - syncs[k - 1]) * 1e6;
    intervals.push_back(us);
    jitter.push_back(std::abs(us - period_s * 1e6));
  }
  std::sort(intervals.begin(), intervals.end());
  std::sort(jitter.begin(), jitter.end());
  SyncJitter j;
  j.syncs = syncs.size();
  j.interval_p50_us = percentile_of_sorted(intervals, 50);
  j.interval_min_us = intervals.front();
  j.interval_max_us = intervals.back();
  j.jitter_p50_us = percentile_of_sorted(jitter, 50);
  j.jitter_p99_us = percentile_of_sorted(jitter, 99);
  j.jitter_max_us = jitter.back();
  return j;
}

std::vector<double> setpoint_to_rpdo(const std::vector<TracedFrame>& frames,
                                     const std::vector<SetpointSeen>& setpoints, std::uint32_t rpdo1_id,
                                     double window_s) {
  std::vector<const TracedFrame*> rpdos;
  for (const TracedFrame& f : frames)
    if (f.id == rpdo1_id && f.len == 6 && controlword(f) == kEnableOperation) rpdos.push_back(&f);
  std::sort(rpdos.begin(), rpdos.end(),
            [](const TracedFrame* a, const TracedFrame* b) { return a->t < b->t; });
  std::vector<double> out;
  for (const SetpointSeen& s : setpoints) {
    auto it = std::lower_bound(rpdos.begin(), rpdos.end(), s.t - 1e-3,
                               [](const TracedFrame* f, double t) { return f->t < t; });
    for (; it != rpdos.end() && (*it)->t <= s.t + window_s; ++it) {
      const std::int64_t d = std::int64_t{target_counts(**it)} - s.counts;
      if (d >= -1 && d <= 1) {
        out.push_back(std::max(0.0, ((*it)->t - s.t) * 1e6));
        break;
      }
    }
  }
  return out;
}

std::optional<SilenceStop> silence_to_stop(const std::vector<TracedFrame>& frames, std::uint8_t node,
                                           double period_s) {
  double last = -1, trace_end = -1;
  for (const TracedFrame& f : frames) {
    trace_end = std::max(trace_end, f.t);
    if (f.id == 0x180u + node || f.id == 0x280u + node || f.id == 0x700u + node) last = std::max(last, f.t);
  }
  // Silent: the rest of the bus goes on for more than 5 periods after the node's last frame.
  if (last < 0 || trace_end - last <= 5 * period_s) return std::nullopt;
  // The bridge must have been following (enable operation) at the silence: a stop from before is no answer.
  const TracedFrame* before = nullptr;
  for (const TracedFrame& f : frames)
    if (f.id > 0x200 && f.id < 0x280 && f.len == 6 && f.t <= last && (!before || f.t >= before->t))
      before = &f;
  if (before == nullptr || controlword(*before) != kEnableOperation) return std::nullopt;
  std::optional<SilenceStop> stop;
  for (const TracedFrame& f : frames) {
    const bool rpdo1 = f.id > 0x200 && f.id < 0x280 && f.len == 6;
    if (!rpdo1 || f.t <= last || controlword(f) == kEnableOperation) continue;
    if (!stop || f.t < stop->stop_t) {
      stop = SilenceStop{last, f.t, controlword(f), (f.t - last) / period_s};
    }
  }
  return stop;
}

}  // namespace rehab::bench
