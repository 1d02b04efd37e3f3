// The UDP drive backend: every tick one datagram with the envelope's command; HOLD and STOP flags; the hold
// datagrams of a deactivation; send failures counted.
#include "udp_drive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rehab/components/udp_datagram.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

safety::JointLimitSet limits() {
  safety::JointLimitSet l;
  l[0] = {-20.0, 40.0, 1.0, 100.0, 2000.0, 100000.0};
  l[1] = {0.0, 70.0, 1.0, 50.0, 2000.0, 100000.0};
  return l;
}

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

TEST(UdpDrive, SendsTheEnvelopesCommandExactly) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 77, c.sink());
  safety::MotionEnvelope env(limits(), 0.01);
  ASSERT_TRUE(env.reset({0.0, 10.0}));
  for (int k = 0; k < 30; ++k) {
    env.track({30.0, 60.0});
    drive.command(env.command(), {false, false});
    drive.step(0.01);
    ASSERT_EQ(c.sent.size(), static_cast<std::size_t>(k + 1));
    const udp::DriveDatagram& d = c.sent.back();
    EXPECT_EQ(d.position_deg[0], env.state()[0].position_deg);
    EXPECT_EQ(d.position_deg[1], env.state()[1].position_deg);
    EXPECT_EQ(d.velocity_deg_s[0], env.state()[0].velocity_deg_s);
    EXPECT_LE(std::abs(d.velocity_deg_s[1]), 50.0 + 1e-9) << "the knee's envelope";
    EXPECT_EQ(d.flags, 0);
    EXPECT_EQ(d.stream_id, 77u);
    EXPECT_EQ(d.seq, static_cast<std::uint64_t>(k));
    EXPECT_EQ(d.time_ns, (k + 1) * 10000000LL);
  }
  EXPECT_EQ(drive.state()[0].position_deg, env.state()[0].position_deg) << "the commanded state";
}

TEST(UdpDrive, HoldAndStopFlagsAreSentAsTheBridgeSaysAndStopComesWithHold) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 1, c.sink());
  safety::MotionEnvelope env(limits(), 0.01);
  ASSERT_TRUE(env.reset({0.0, 10.0}));
  drive.command(env.command(), {true, false});
  drive.step(0.01);
  EXPECT_EQ(c.sent.back().flags, udp::kHoldFlag);
  drive.command(env.command(), {false, true});
  drive.step(0.01);
  EXPECT_EQ(c.sent.back().flags, udp::kHoldFlag | udp::kStopFlag);
  EXPECT_TRUE(drive.holding() == false);
}

TEST(UdpDrive, SendHoldSendsZeroVelocityHoldsAtTheLastPosition) {
  Captured c;
  UdpDrive drive(limits(), {0.0, 10.0}, 5, c.sink());
  safety::MotionEnvelope env(limits(), 0.01);
  ASSERT_TRUE(env.reset({0.0, 10.0}));
  for (int k = 0; k < 5; ++k) {
    env.track({30.0, 60.0});
    drive.command(env.command(), {false, false});
    drive.step(0.01);
  }
  drive.send_hold(3, 0.01, true);
  ASSERT_EQ(c.sent.size(), 8u);
  for (std::size_t k = 5; k < 8; ++k) {
    EXPECT_EQ(c.sent[k].flags, udp::kHoldFlag | udp::kStopFlag) << k;
    EXPECT_EQ(c.sent[k].position_deg, c.sent[4].position_deg) << k;
    EXPECT_EQ(c.sent[k].velocity_deg_s[0], 0.0) << k;
    EXPECT_EQ(c.sent[k].seq, k);
  }
  EXPECT_TRUE(drive.holding());
}

TEST(UdpDrive, CountsSendFailuresAndRejectsBadConfiguration) {
  Captured c;
  c.fail = true;
  UdpDrive drive(limits(), {0.0, 10.0}, 1, c.sink());
  drive.step(0.01);
  drive.step(0.01);
  EXPECT_EQ(drive.send_failures(), 2u);
  EXPECT_EQ(drive.datagrams_sent(), 0u);
  EXPECT_THROW(UdpDrive(limits(), {50.0, 10.0}, 1, c.sink()), InputError);
  EXPECT_THROW(UdpDrive(limits(), {0.0, 10.0}, 1, UdpDrive::Send{}), std::invalid_argument);
}

}  // namespace
}  // namespace rehab::components
