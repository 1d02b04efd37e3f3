// Stamp and sequence conventions of the topics (docs/TOPICS.md).
#include "rehab/components/messages.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace rehab::components {
namespace {

TEST(Messages, StampsOfA100HzGridReadBackBitExact) {
  for (long k = 0; k < 400000; k += 7) {
    const double t = static_cast<double>(k) / 100.0;  // rehab::resample's grid
    const auto s = to_stamp(t);
    ASSERT_TRUE(s);
    EXPECT_EQ(to_seconds(*s), t) << k;
  }
  const auto s = to_stamp(1.5);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->sec(), 1);
  EXPECT_EQ(s->nanosec(), 500000000u);
}

TEST(Messages, StampsRefuseWhatTheyCannotHold) {
  EXPECT_FALSE(to_stamp(std::nan("")));
  EXPECT_FALSE(to_stamp(-0.5));
  EXPECT_FALSE(to_stamp(INFINITY));
  EXPECT_FALSE(to_stamp(3e9));
}

TEST(Messages, StampsFromNanosecondsEqualStampsFromSeconds) {
  for (long k = 0; k < 400000; k += 7) {
    const auto a = to_stamp(static_cast<double>(k) / 100.0);
    const auto b = stamp_from_ns(static_cast<std::int64_t>(k) * 10000000);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->sec(), b->sec());
    EXPECT_EQ(a->nanosec(), b->nanosec());
  }
  EXPECT_FALSE(stamp_from_ns(-1));
  EXPECT_FALSE(stamp_from_ns(2147483647LL * 1000000000LL));
  ASSERT_TRUE(stamp_from_ns(2147483646999999999LL));
}

TEST(Messages, SequenceInFrameId) {
  EXPECT_EQ(seq_frame_id(0), "seq=0");
  EXPECT_EQ(parse_seq_frame_id(seq_frame_id(123456789012ULL)), 123456789012ULL);
  EXPECT_FALSE(parse_seq_frame_id(""));
  EXPECT_FALSE(parse_seq_frame_id("seq="));
  EXPECT_FALSE(parse_seq_frame_id("seq=-1"));
  EXPECT_FALSE(parse_seq_frame_id("seq=12x"));
  EXPECT_FALSE(parse_seq_frame_id("base_link"));
}

TEST(Messages, TypeNamesOnTheWireAreRos2s) {
  EXPECT_STREQ(sensor_msgs::msg::JointStatePubSubType().getName(), "sensor_msgs::msg::dds_::JointState_");
  EXPECT_STREQ(trajectory_msgs::msg::JointTrajectoryPubSubType().getName(),
               "trajectory_msgs::msg::dds_::JointTrajectory_");
  EXPECT_STREQ(diagnostic_msgs::msg::DiagnosticArrayPubSubType().getName(),
               "diagnostic_msgs::msg::dds_::DiagnosticArray_");
  EXPECT_STREQ(rehab_msgs::msg::LifecycleCommandPubSubType().getName(),
               "rehab_msgs::msg::dds_::LifecycleCommand_");
}

}  // namespace
}  // namespace rehab::components
