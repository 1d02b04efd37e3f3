#include "cia402_trace_stats.hpp"

#include <gtest/gtest.h>

#include "rehab/core/error.hpp"

namespace rehab::bench {
namespace {

// A pcap worked by hand (libpcap's format, LINKTYPE_CAN_SOCKETCAN): the 24-byte global header, then per
// frame a 16-byte record header (seconds, microseconds, captured and original length, little-endian) and the
// 16-byte SocketCAN frame (can_id big-endian, length, 3 reserved bytes, 8 data bytes).
const std::vector<std::uint8_t> kHeader = {
    0xD4, 0xC3, 0xB2, 0xA1,  // magic 0xA1B2C3D4 little-endian: microsecond stamps
    0x02, 0x00, 0x04, 0x00,  // version 2.4
    0x00, 0x00, 0x00, 0x00,  // thiszone
    0x00, 0x00, 0x00, 0x00,  // sigfigs
    0x10, 0x00, 0x00, 0x00,  // snaplen 16
    0xE3, 0x00, 0x00, 0x00,  // link type 227
};

std::vector<std::uint8_t> with(std::vector<std::uint8_t> a, const std::vector<std::uint8_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// SYNCs (COB-ID 0x080, no data) at 100.000000, 100.010200, 100.019900 and 100.030000 s: intervals 10.2,
// 9.7 and 10.1 ms, so at 10 ms the jitter is 200, 300 and 100 us. RPDO1 of node 2 (0x202) at 100.012000:
// controlword 0x000F (0F 00), target 728178 = 0x000B1C72 (72 1C 0B 00).
const std::vector<std::uint8_t> kRecords = {
    // 100 s = 0x64; 0 us; 16, 16 bytes; can_id 00 00 00 80, len 0
    0x64, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00,  //
    0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00, 0, 0, 0, 0, 0, 0, 0, 0,                          //
    // 10200 us = 0x27D8
    0x64, 0x00, 0x00, 0x00, 0xD8, 0x27, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00,  //
    0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00, 0, 0, 0, 0, 0, 0, 0, 0,                          //
    // 12000 us = 0x2EE0: 0x202 [6] 0F 00 72 1C 0B 00
    0x64, 0x00, 0x00, 0x00, 0xE0, 0x2E, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00,  //
    0x00, 0x00, 0x02, 0x02, 0x06, 0x00, 0x00, 0x00, 0x0F, 0x00, 0x72, 0x1C, 0x0B, 0x00, 0, 0,        //
    // 19900 us = 0x4DBC
    0x64, 0x00, 0x00, 0x00, 0xBC, 0x4D, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00,  //
    0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00, 0, 0, 0, 0, 0, 0, 0, 0,                          //
    // 30000 us = 0x7530
    0x64, 0x00, 0x00, 0x00, 0x30, 0x75, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00,  //
    0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00, 0, 0, 0, 0, 0, 0, 0, 0,                          //
};

TEST(Cia402TraceStats, APcapWorkedByHandIsRead) {
  const auto frames = parse_can_pcap(with(kHeader, kRecords), "test.pcap");
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_DOUBLE_EQ(frames[0].t, 100.0);
  EXPECT_EQ(frames[0].id, 0x080u);
  EXPECT_EQ(frames[0].len, 0u);
  EXPECT_NEAR(frames[2].t, 100.012, 1e-9);
  EXPECT_EQ(frames[2].id, 0x202u);
  EXPECT_EQ(frames[2].len, 6u);
  EXPECT_EQ(frames[2].data[0], 0x0F);
  EXPECT_EQ(frames[2].data[5], 0x00);
  EXPECT_EQ(frames[2].data[4], 0x0B);
}

TEST(Cia402TraceStats, SyncJitterIsTheIntervalsDistanceFromThePeriod) {
  const auto frames = parse_can_pcap(with(kHeader, kRecords), "test.pcap");
  const SyncJitter j = sync_jitter(frames, 0.01, 0.0, 1e9);
  EXPECT_EQ(j.syncs, 4u);
  EXPECT_NEAR(j.interval_min_us, 9700, 1e-3);
  EXPECT_NEAR(j.interval_max_us, 10200, 1e-3);
  EXPECT_NEAR(j.interval_p50_us, 10100, 1e-3);
  // Sorted jitter 100, 200, 300 us: p50 200; p99 at rank 0.99 x 2 = 1.98: 200 + 0.98 x 100 = 298.
  EXPECT_NEAR(j.jitter_p50_us, 200, 1e-3);
  EXPECT_NEAR(j.jitter_p99_us, 298, 1e-3);
  EXPECT_NEAR(j.jitter_max_us, 300, 1e-3);
  // A window with fewer than 3 SYNCs is an error, not a figure.
  EXPECT_THROW(sync_jitter(frames, 0.01, 100.015, 1e9), InputError);
  EXPECT_THROW(sync_jitter(frames, 0.0, 0.0, 1e9), InputError);
}

TEST(Cia402TraceStats, ASetpointIsMatchedToTheRpdoCarryingItsCounts) {
  const auto frames = parse_can_pcap(with(kHeader, kRecords), "test.pcap");
  const std::vector<SetpointSeen> seen = {
      {100.005, 728178},   // on the bus 7 ms later
      {100.0125, 728177},  // within a count, and already on the bus 0.5 ms before the probe took it: 0
      {100.005, 728180},   // two counts off: no match
      {100.0135, 728178},  // the RPDO is 1.5 ms before it, beyond the 1 ms allowed: no match
  };
  const std::vector<double> us = setpoint_to_rpdo(frames, seen, 0x202, 0.1);
  ASSERT_EQ(us.size(), 2u);
  EXPECT_NEAR(us[0], 7000, 1e-3);
  EXPECT_EQ(us[1], 0.0);
  EXPECT_TRUE(setpoint_to_rpdo(frames, seen, 0x203, 0.1).empty()) << "another node's RPDO1";
  EXPECT_TRUE(setpoint_to_rpdo(frames, {{100.005, 728178}}, 0x202, 0.005).empty()) << "beyond the window";
}

// One record from its parts (the layout of kRecords, proven above).
std::vector<std::uint8_t> record(std::uint32_t sec, std::uint32_t usec, std::uint32_t id,
                                 std::vector<std::uint8_t> data) {
  std::vector<std::uint8_t> r(32, 0);
  for (int k = 0; k < 4; ++k) {
    r[k] = static_cast<std::uint8_t>(sec >> (8 * k));
    r[4 + k] = static_cast<std::uint8_t>(usec >> (8 * k));
  }
  r[8] = r[12] = 16;
  r[16] = static_cast<std::uint8_t>(id >> 24);
  r[17] = static_cast<std::uint8_t>(id >> 16);
  r[18] = static_cast<std::uint8_t>(id >> 8);
  r[19] = static_cast<std::uint8_t>(id);
  r[20] = static_cast<std::uint8_t>(data.size());
  for (std::size_t k = 0; k < data.size(); ++k) r[24 + k] = data[k];
  return r;
}

TEST(Cia402TraceStats, TheStopAfterASilentDriveIsCountedInPeriods) {
  std::vector<std::uint8_t> b = kHeader;
  // Node 2's RPDO1 enable operation (0x000F) at 100.0002; node 3 last heard at 100.001 (heartbeat 0x703 [1]
  // 05); node 2's RPDO1 still enable operation at 100.010,
  // quick stop (0x0002) at 100.036: 35 ms = 3.5 periods of 10 ms; the bus goes on to 100.100.
  b = with(b, record(100, 200, 0x202, {0x0F, 0x00, 0, 0, 0, 0}));  // following at the silence
  b = with(b, record(100, 500, 0x183, {0x27, 0x06, 0, 0, 0, 0}));
  b = with(b, record(100, 1000, 0x703, {0x05}));
  b = with(b, record(100, 10000, 0x202, {0x0F, 0x00, 0, 0, 0, 0}));
  b = with(b, record(100, 36000, 0x202, {0x02, 0x00, 0, 0, 0, 0}));
  b = with(b, record(100, 46000, 0x202, {0x00, 0x00, 0, 0, 0, 0}));
  b = with(b, record(100, 100000, 0x080, {}));
  const auto frames = parse_can_pcap(b, "silence.pcap");
  const auto stop = silence_to_stop(frames, 3, 0.01);
  ASSERT_TRUE(stop.has_value());
  EXPECT_NEAR(stop->last_frame_t, 100.001, 1e-9);
  EXPECT_NEAR(stop->stop_t, 100.036, 1e-9);
  EXPECT_EQ(stop->stop_controlword, 0x0002);
  EXPECT_NEAR(stop->periods, 3.5, 1e-6);
  // Node 2 talks to the end (its RPDO1 is the bridge's, not its own frames): never silent.
  EXPECT_FALSE(silence_to_stop(frames, 2, 0.01).has_value());
  // The bus ending 30 ms after node 3's last frame is the end of the run, not a silence.
  const auto short_run = parse_can_pcap(
      with(with(kHeader, record(100, 1000, 0x703, {0x05})), record(100, 31000, 0x080, {})), "short.pcap");
  EXPECT_FALSE(silence_to_stop(short_run, 3, 0.01).has_value());
  // Already stopped at the silence (the last RPDO1 before it is disable voltage 0x0000): no figure.
  std::vector<std::uint8_t> stopped = kHeader;
  stopped = with(stopped, record(100, 500, 0x202, {0x00, 0x00, 0, 0, 0, 0}));
  stopped = with(stopped, record(100, 1000, 0x703, {0x05}));
  stopped = with(stopped, record(100, 11000, 0x202, {0x00, 0x00, 0, 0, 0, 0}));
  stopped = with(stopped, record(100, 100000, 0x080, {}));
  EXPECT_FALSE(silence_to_stop(parse_can_pcap(stopped, "stopped.pcap"), 3, 0.01).has_value());
}

TEST(Cia402TraceStats, ABadPcapIsAnErrorNamingTheFileAndTheFault) {
  auto message = [](const std::vector<std::uint8_t>& b) {
    try {
      parse_can_pcap(b, "bad.pcap");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({0xD4, 0xC3}).find("bad.pcap: 2 bytes, shorter than"), std::string::npos);
  auto wrong_magic = kHeader;
  wrong_magic[0] = 0x4D;  // the nanosecond magic A1B23C4D
  EXPECT_NE(message(wrong_magic).find("not a little-endian microsecond pcap"), std::string::npos);
  auto ethernet = kHeader;
  ethernet[20] = 1;
  EXPECT_NE(message(ethernet).find("link type 1, not LINKTYPE_CAN_SOCKETCAN"), std::string::npos);
  auto cut = with(kHeader, kRecords);
  cut.resize(cut.size() - 3);
  EXPECT_NE(message(cut).find("is cut short (frame)"), std::string::npos) << message(cut);
  auto long_record = with(kHeader, kRecords);
  long_record[24 + 8] = 20;
  EXPECT_NE(message(long_record).find("holds 20 bytes, not a 16-byte SocketCAN frame"), std::string::npos);
  auto fd = with(kHeader, kRecords);
  fd[24 + 16 + 4] = 64;
  EXPECT_NE(message(fd).find("frame length 64 above 8"), std::string::npos);
  EXPECT_THROW(read_can_pcap("/nonexistent/drive.pcap"), InputError);
}

}  // namespace
}  // namespace rehab::bench
