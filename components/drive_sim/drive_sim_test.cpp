// The reference drive's core in simulated time: it follows commands, its watchdog holds at the documented
// time and brakes within the acceleration limit, it resumes only without HOLD, a new stream is a new bridge
// run, stale datagrams are ignored, refusals are counted, and faults (position limit, injected) latch.
#include "drive_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

constexpr double kPeriod = 0.01;

DriveSimConfig config() {
  DriveSimConfig c;
  c.limits[0] = {-30.0, 60.0, 2.0, 400.0, 8000.0, 500000.0};
  c.limits[1] = {-5.0, 80.0, 2.0, 700.0, 15000.0, 1000000.0};
  c.dynamics = {4.0, 1.0};
  c.initial_deg = {0.0, 10.0};
  c.command_rate_hz = 100.0;
  c.watchdog_s = watchdog_for_rate(100.0);
  c.stream_id = 5;
  return c;
}

// A bridge on the other end: its datagrams, its control time.
struct Bridge {
  std::uint32_t stream_id = 77;
  std::uint64_t seq = 100;
  udp::DecodeError send(DriveSimulator& drive, double t, JointVector position, std::uint16_t flags = 0,
                        JointVector velocity = {0.0, 0.0}) {
    udp::DriveDatagram d;
    d.stream_id = stream_id;
    d.seq = seq++;
    d.time_ns = std::llround(t * 1e9);
    d.flags = flags;
    d.position_deg = position;
    d.velocity_deg_s = velocity;
    const auto b = udp::encode(d);
    return drive.receive(b.data(), b.size(), t);
  }
};

TEST(DriveSimulator, WatchdogIsThreePeriodsPlusTwentyMilliseconds) {
  EXPECT_DOUBLE_EQ(watchdog_for_rate(100.0), 0.05);
  EXPECT_DOUBLE_EQ(watchdog_for_rate(50.0), 0.08);
}

TEST(DriveSimulator, HoldsAtStartAndReportsNoCommand) {
  DriveSimulator drive(config(), 10.0);
  const udp::DriveStateDatagram s = drive.tick(10.5);
  EXPECT_EQ(s.flags, udp::kHoldingFlag | udp::kNoCommandFlag);
  EXPECT_EQ(s.stream_id, 5u);
  EXPECT_EQ(s.time_ns, 500000000);
  EXPECT_NEAR(s.position_deg[0], 0.0, 1e-12);
  EXPECT_NEAR(s.position_deg[1], 10.0, 1e-12);
  const auto bytes = udp::encode(s);
  EXPECT_TRUE(udp::decode_drive_state(bytes.data(), bytes.size())) << "what it sends is a valid drive state";
}

TEST(DriveSimulator, FollowsARampAndEchoesTheLastCommand) {
  DriveSimulator drive(config(), 0.0);
  Bridge bridge;
  double t = 0.0;
  for (int k = 1; k <= 200; ++k) {  // 20 deg/s on the hip for 2 s
    t = k * kPeriod;
    ASSERT_EQ(bridge.send(drive, t, {0.2 * k, 10.0}, 0, {20.0, 0.0}), udp::DecodeError::kNone);
    drive.tick(t + 0.005);
  }
  const udp::DriveStateDatagram s = drive.tick(t + 0.005);
  EXPECT_EQ(s.flags, 0);
  EXPECT_EQ(s.command_stream_id, 77u);
  EXPECT_EQ(s.command_seq, 299u);
  EXPECT_NEAR(s.velocity_deg_s[0], 20.0, 0.5) << "settled on the ramp's speed";
  EXPECT_NEAR(s.position_deg[0], 40.0, 2.0) << "a lag of about 2 z / w = 80 ms at most";
  EXPECT_LT(s.position_deg[0], 40.0);
  EXPECT_NEAR(s.position_deg[1], 10.0, 1e-9);
  EXPECT_EQ(drive.counters().applied, 200u);
  EXPECT_EQ(drive.counters().stream_restarts, 1u);
}

TEST(DriveSimulator, WatchdogHoldsAfterItsTimeAndBrakesWithinTheAccelerationLimit) {
  DriveSimulator drive(config(), 0.0);
  Bridge bridge;
  double t = 0.0;
  for (int k = 1; k <= 15; ++k) {  // 300 deg/s on the hip, then the datagrams stop
    t = k * kPeriod;
    bridge.send(drive, t, {3.0 * k, 10.0}, 0, {300.0, 0.0});
    drive.tick(t);
  }
  const double last = t;
  double prev_v = drive.state()[0].velocity_deg_s, peak_accel = 0.0;
  double tripped_at = -1.0;
  for (double now = last + 0.001; now < last + 2.0; now += 0.001) {  // a 1 kHz tick
    const udp::DriveStateDatagram s = drive.tick(now);
    peak_accel = std::max(peak_accel, std::abs(s.velocity_deg_s[0] - prev_v) / 0.001);
    prev_v = s.velocity_deg_s[0];
    if (tripped_at < 0.0 && (s.flags & udp::kWatchdogFlag)) {
      tripped_at = now;
      EXPECT_TRUE(s.flags & udp::kHoldingFlag);
    }
  }
  ASSERT_GT(tripped_at, 0.0);
  EXPECT_GT(tripped_at - last, 0.05);
  EXPECT_LE(tripped_at - last, 0.05 + 0.001 + 1e-9) << "within one tick of the watchdog time";
  EXPECT_NEAR(drive.last_watchdog_latency_s(), tripped_at - last, 1e-9);
  EXPECT_EQ(drive.counters().watchdog_holds, 1u);
  EXPECT_NEAR(drive.state()[0].velocity_deg_s, 0.0, 1e-3) << "at standstill";
  EXPECT_LT(peak_accel, 8000.0 * 1.01) << "it brakes within the limit, it does not stop dead";
  EXPECT_NEAR(drive.state()[0].position_deg, 45.0 + 300.0 * 300.0 / (2 * 8000.0), 0.5)
      << "the last command plus the braking distance";
}

TEST(DriveSimulator, AfterAWatchdogHoldOnlyACommandWithoutHoldResumes) {
  DriveSimulator drive(config(), 0.0);
  Bridge bridge;
  bridge.send(drive, 0.01, {0.0, 10.0});
  drive.tick(0.2);
  ASSERT_TRUE(drive.watchdog_tripped());
  for (int k = 0; k < 20; ++k) {  // HOLD datagrams (a stopped bridge): the watchdog is fed, the hold stays
    bridge.send(drive, 0.21 + k * kPeriod, {30.0, 40.0}, udp::kHoldFlag | udp::kStopFlag);
    const udp::DriveStateDatagram s = drive.tick(0.21 + k * kPeriod + 0.005);
    EXPECT_EQ(s.flags, udp::kHoldingFlag) << "commanded hold, not the watchdog's any more";
  }
  EXPECT_NEAR(drive.state()[0].position_deg, 0.0, 1e-9) << "a HOLD datagram after the hold moves nothing";
  bridge.send(drive, 0.5, {0.5, 10.0});
  EXPECT_FALSE(drive.holding());
  drive.tick(1.5);
  EXPECT_NEAR(drive.state()[0].position_deg, 0.5, 1e-3) << "followed again";
}

TEST(DriveSimulator, FollowsTheBridgesHoldDatagramsWhileItBrakes) {
  DriveSimulator drive(config(), 0.0);
  Bridge bridge;
  bridge.send(drive, 0.01, {0.0, 10.0});
  for (int k = 2; k < 50; ++k) {  // HOLD|STOP while the bridge's envelope brakes: the drive follows
    bridge.send(drive, k * kPeriod, {0.1 * k, 10.0}, udp::kHoldFlag | udp::kStopFlag);
    EXPECT_TRUE(drive.tick(k * kPeriod + 0.005).flags & udp::kHoldingFlag);
  }
  drive.tick(2.0);
  EXPECT_NEAR(drive.state()[0].position_deg, 4.9, 1e-2);
}

TEST(DriveSimulator, ANewStreamIsANewBridgeRunAndStaleDatagramsAreIgnored) {
  DriveSimulator drive(config(), 0.0);
  Bridge bridge;
  bridge.send(drive, 0.01, {1.0, 10.0});
  bridge.seq = 50;  // behind: a late or repeated datagram
  bridge.send(drive, 0.02, {20.0, 10.0});
  EXPECT_EQ(drive.counters().stale, 1u);
  drive.tick(1.0);
  EXPECT_NEAR(drive.state()[0].position_deg, 1.0, 1e-3);
  Bridge restarted;
  restarted.stream_id = 78;
  restarted.seq = 0;  // a new run may start anywhere, behind the old one included
  restarted.send(drive, 1.01, {2.0, 10.0});
  EXPECT_EQ(drive.counters().stream_restarts, 2u);
  const udp::DriveStateDatagram s = drive.tick(2.0);
  EXPECT_EQ(s.command_stream_id, 78u);
  EXPECT_EQ(s.command_seq, 0u);
  EXPECT_NEAR(s.position_deg[0], 2.0, 1e-3);
}

TEST(DriveSimulator, RefusedDatagramsAreCountedAndDoNotFeedTheWatchdog) {
  DriveSimulator drive(config(), 0.0);
  Bridge bridge;
  bridge.send(drive, 0.01, {0.0, 10.0});
  udp::DriveStateDatagram state;  // a drive state sent to a drive: the wrong kind
  const auto wrong = udp::encode(state);
  for (int k = 0; k < 10; ++k)
    EXPECT_EQ(drive.receive(wrong.data(), wrong.size(), 0.02 + 0.01 * k), udp::DecodeError::kBadKind);
  const std::uint8_t junk[3] = {1, 2, 3};
  EXPECT_EQ(drive.receive(junk, sizeof junk, 0.05), udp::DecodeError::kTooShort);
  drive.tick(0.07);
  EXPECT_TRUE(drive.watchdog_tripped());
  EXPECT_EQ(drive.counters().refused[static_cast<std::size_t>(udp::DecodeError::kBadKind)], 10u);
  EXPECT_EQ(drive.counters().refused[static_cast<std::size_t>(udp::DecodeError::kTooShort)], 1u);
}

TEST(DriveSimulator, InjectedFaultLatchesAndHolds) {
  DriveSimConfig c = config();
  c.fault_after_s = 0.5;
  DriveSimulator drive(c, 0.0);
  Bridge bridge;
  double t = 0.0;
  for (int k = 1; k <= 100; ++k) {
    t = k * kPeriod;
    bridge.send(drive, t, {0.1 * k, 10.0});
    const udp::DriveStateDatagram s = drive.tick(t);
    EXPECT_EQ(s.flags & udp::kFaultFlag, t < 0.51 - 1e-9 ? 0 : udp::kFaultFlag) << t;
    if (s.flags & udp::kFaultFlag) {
      EXPECT_EQ(s.fault_code, static_cast<std::uint16_t>(udp::DriveFault::kInjected));
      EXPECT_TRUE(s.flags & udp::kHoldingFlag);
    }
  }
  EXPECT_TRUE(drive.faulted());
  EXPECT_LT(drive.state()[0].position_deg, 6.0) << "held near 5 deg, never followed to 10";
  Bridge restarted;
  restarted.stream_id = 1;
  restarted.send(drive, 2.0, {0.0, 10.0});
  EXPECT_TRUE(drive.tick(2.1).flags & udp::kFaultFlag) << "latched through a new stream";
}

TEST(DriveSimulator, APositionBeyondTheHardLimitIsAFault) {
  DriveSimConfig c = config();
  c.limits[0].max_position_deg = 20.0;  // a drive whose limits are narrower than the bridge's commands
  DriveSimulator drive(c, 0.0);
  Bridge bridge;
  for (int k = 1; k <= 300; ++k) {
    bridge.send(drive, k * kPeriod, {std::min(0.2 * k, 25.0), 10.0});
    drive.tick(k * kPeriod);
  }
  EXPECT_EQ(drive.fault(), udp::DriveFault::kPositionLimit);
  EXPECT_LE(drive.state()[0].position_deg, 20.0);
  EXPECT_GT(drive.state()[0].position_deg, 19.0);
}

TEST(DriveSimulator, BadConfigurationIsAClearError) {
  DriveSimConfig c = config();
  c.initial_deg[1] = 90.0;
  EXPECT_THROW(DriveSimulator(c, 0.0), InputError);
  c = config();
  c.watchdog_s = 0.0;
  EXPECT_THROW(DriveSimulator(c, 0.0), InputError);
  c = config();
  c.fault_after_s = -1.0;
  EXPECT_THROW(DriveSimulator(c, 0.0), InputError);
  c = config();
  c.dynamics.natural_frequency_hz = 0.0;
  EXPECT_THROW(DriveSimulator(c, 0.0), InputError);
}

}  // namespace
}  // namespace rehab::components
