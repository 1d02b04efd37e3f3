// The UDP drive backend: every tick one datagram with the limited command; position and velocity limits,
// hold and stop flags, the same guard and latched stop as the simulated joints.
#include "udp_drive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rehab/components/udp_datagram.hpp"

namespace rehab::components {
namespace {

JointLimitSet limits() { return {{{-20.0, 40.0, 100.0}, {0.0, 70.0, 50.0}}}; }

struct Captured {
  std::vector<udp::DriveDatagram> sent;
  bool fail = false;
  UdpDrive::Send sink() {
    return [this](const std::vector<std::uint8_t>& b) {
      const auto d = udp::decode_drive(b.data(), b.size());
      EXPECT_TRUE(d) << udp::to_string(d.error);
      sent.push_back(d.datagram);
      return !fail;
    };
  }
};

TEST(UdpDrive, ReferenceWithinReachIsSentExactly) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 77, c.sink());
  LimitGuard guard(limits());
  EXPECT_EQ(drive.set_reference({0.5, 10.25}, guard), GuardVerdict::kPass);
  drive.step(0.01);
  ASSERT_EQ(c.sent.size(), 1u);
  EXPECT_EQ(c.sent[0].position_deg[0], 0.5);
  EXPECT_EQ(c.sent[0].position_deg[1], 10.25);
  EXPECT_NEAR(c.sent[0].velocity_deg_s[0], 50.0, 1e-9);
  EXPECT_EQ(c.sent[0].flags, 0);
  EXPECT_EQ(c.sent[0].stream_id, 77u);
  EXPECT_EQ(c.sent[0].seq, 0u);
  EXPECT_EQ(c.sent[0].time_ns, 10000000);
  EXPECT_EQ(drive.state()[0].position_deg, 0.5);  // the commanded state
}

TEST(UdpDrive, SendHoldStopsAMovingCommandInEveryDatagram) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 5, c.sink());
  LimitGuard guard(limits());
  ASSERT_EQ(drive.set_reference({40.0, 70.0}, guard), GuardVerdict::kPass);
  drive.step(0.01);  // moving: 1 deg and 0.5 deg per tick
  drive.send_hold(3, 0.01);
  ASSERT_EQ(c.sent.size(), 4u);
  EXPECT_EQ(c.sent[0].flags, 0);
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_EQ(c.sent[k].flags, udp::kHoldFlag) << k;
    EXPECT_EQ(c.sent[k].position_deg, c.sent[0].position_deg) << k;
    EXPECT_EQ(c.sent[k].velocity_deg_s[0], 0.0) << k;
    EXPECT_EQ(c.sent[k].velocity_deg_s[1], 0.0) << k;
    EXPECT_EQ(c.sent[k].seq, k);
  }
  EXPECT_TRUE(drive.holding());
}

TEST(UdpDrive, BeyondTheLimitsTheCommandIsClampedAndSlewed) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 1, c.sink());
  LimitGuard guard(limits());
  EXPECT_EQ(drive.set_reference({100.0, -30.0}, guard), GuardVerdict::kClamped);
  for (int i = 0; i < 100; ++i) drive.step(0.01);
  ASSERT_EQ(c.sent.size(), 100u);
  double prev_hip = 0.0, prev_knee = 10.0;
  for (const auto& d : c.sent) {
    EXPECT_LE(d.position_deg[0] - prev_hip, 100.0 * 0.01 + 1e-9);
    EXPECT_LE(prev_knee - d.position_deg[1], 50.0 * 0.01 + 1e-9);
    EXPECT_LE(std::abs(d.velocity_deg_s[0]), 100.0 + 1e-9);
    EXPECT_LE(std::abs(d.velocity_deg_s[1]), 50.0 + 1e-9);
    EXPECT_LE(d.position_deg[0], 40.0);
    EXPECT_GE(d.position_deg[1], 0.0);
    prev_hip = d.position_deg[0];
    prev_knee = d.position_deg[1];
    EXPECT_EQ(d.seq, static_cast<std::uint64_t>(&d - c.sent.data()));
  }
  EXPECT_EQ(c.sent.back().position_deg[0], 40.0);  // reached the limit exactly
  EXPECT_EQ(c.sent.back().position_deg[1], 0.0);
  EXPECT_EQ(c.sent.back().velocity_deg_s[0], 0.0);
  EXPECT_EQ(c.sent[5].position_deg[0], 6.0);  // 1 deg per 10 ms tick at 100 deg/s
}

TEST(UdpDrive, HoldFreezesTheCommandAndFlagsIt) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 1, c.sink());
  LimitGuard guard(limits());
  (void)drive.set_reference({30.0, 10.0}, guard);
  for (int i = 0; i < 5; ++i) drive.step(0.01);
  drive.hold();
  EXPECT_TRUE(drive.holding());
  for (int i = 0; i < 5; ++i) drive.step(0.01);
  ASSERT_EQ(c.sent.size(), 10u);
  EXPECT_EQ(c.sent[4].flags, 0);
  for (std::size_t i = 5; i < 10; ++i) {
    EXPECT_EQ(c.sent[i].flags, udp::kHoldFlag);
    EXPECT_EQ(c.sent[i].position_deg[0], c.sent[4].position_deg[0]);
    EXPECT_EQ(c.sent[i].velocity_deg_s[0], 0.0);
  }
  (void)drive.set_reference({31.0, 10.0}, guard);  // a new reference ends the hold
  drive.step(0.01);
  EXPECT_EQ(c.sent.back().flags, 0);
}

TEST(UdpDrive, NonFiniteReferenceLatchesStopAndTheDriveIsTold) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 1, c.sink());
  LimitGuard guard(limits());
  EXPECT_EQ(drive.set_reference({std::nan(""), 0.0}, guard), GuardVerdict::kStop);
  EXPECT_TRUE(drive.stopped());
  EXPECT_EQ(drive.set_reference({10.0, 10.0}, guard), GuardVerdict::kStop);
  drive.step(0.01);
  EXPECT_EQ(c.sent.back().flags, udp::kHoldFlag | udp::kStopFlag);
  EXPECT_EQ(c.sent.back().position_deg[0], 0.0);
  drive.reset_stop();
  EXPECT_EQ(drive.set_reference({10.0, 10.0}, guard), GuardVerdict::kPass);
  drive.step(0.01);
  EXPECT_EQ(c.sent.back().flags, 0);
}

TEST(UdpDrive, CountsSendFailuresAndRejectsBadConfiguration) {
  Captured c;
  c.fail = true;
  UdpDrive drive(limits(), {0.0, 10.0}, 1, c.sink());
  drive.step(0.01);
  drive.step(0.01);
  EXPECT_EQ(drive.send_failures(), 2u);
  EXPECT_EQ(drive.datagrams_sent(), 0u);
  EXPECT_THROW(UdpDrive(limits(), {50.0, 10.0}, 1, c.sink()), std::invalid_argument);
  EXPECT_THROW(UdpDrive(limits(), {0.0, 10.0}, 1, UdpDrive::Send{}), std::invalid_argument);
}

}  // namespace
}  // namespace rehab::components
