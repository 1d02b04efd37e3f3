// The test folder's generic ros2msg CDR decoder (ros2msg_cdr.hpp) against the rig's own serializers: every
// rig type's definition text (what the console advertises) decodes what Fast DDS wrote, field for field.
#include "ros2msg_cdr.hpp"

#include <gtest/gtest.h>

#include "rehab/bag/message_definitions.hpp"
#include "rehab/bag/rig_bag.hpp"
#include "rehab/components/topics.hpp"

namespace rehab::console::test {
namespace {

Ros2MsgSchema schema_of(const std::string& type) {
  const std::string text = bag::message_definition(type);
  EXPECT_FALSE(text.empty()) << type;
  return Ros2MsgSchema::parse(type, text);
}

TEST(Ros2MsgCdr, EveryRigTypeDefinitionParses) {
  for (const components::RigTopic& t : components::rig_topics())
    EXPECT_NO_THROW(schema_of(t.ros_type)) << t.ros_type;
}

TEST(Ros2MsgCdr, JointStateDecodesAsTheTypedDecode) {
  sensor_msgs::msg::JointState m;
  m.header().stamp().sec(12);
  m.header().stamp().nanosec(340000000);
  m.header().frame_id("seq=17");
  m.name({"left_hip_flexion", "left_knee_flexion"});
  m.position({0.25, -1.5});
  m.velocity({1e-3});
  const MsgValue v =
      schema_of("sensor_msgs/msg/JointState").decode(bag::to_cdr<sensor_msgs::msg::JointStatePubSubType>(m));
  EXPECT_EQ(v.field("header").field("stamp").field("sec").number(), 12);
  EXPECT_EQ(v.field("header").field("stamp").field("nanosec").number(), 340000000);
  EXPECT_EQ(v.field("header").field("frame_id").text(), "seq=17");
  EXPECT_EQ(v.field("name").texts(), m.name());
  EXPECT_EQ(v.field("position").numbers(), m.position());
  EXPECT_EQ(v.field("velocity").numbers(), m.velocity());
  EXPECT_TRUE(v.field("effort").list().empty());
}

TEST(Ros2MsgCdr, NestedSequencesOfStructsDecode) {
  diagnostic_msgs::msg::DiagnosticArray a;
  diagnostic_msgs::msg::DiagnosticStatus s;
  s.level(1);
  s.name("rehab/mapper");
  s.message("active: warn");
  s.hardware_id("rig");
  diagnostic_msgs::msg::KeyValue kv;
  kv.key("mode");
  kv.value("whole-cycle");
  s.values({kv, kv});
  a.status({s});
  const MsgValue v = schema_of("diagnostic_msgs/msg/DiagnosticArray")
                         .decode(bag::to_cdr<diagnostic_msgs::msg::DiagnosticArrayPubSubType>(a));
  const MsgValue& st = v.field("status").at(0);
  EXPECT_EQ(st.field("level").number(), 1);
  EXPECT_EQ(st.field("name").text(), "rehab/mapper");
  EXPECT_EQ(st.field("values").at(1).field("value").text(), "whole-cycle");

  trajectory_msgs::msg::JointTrajectory t;
  t.joint_names({"h", "k"});
  trajectory_msgs::msg::JointTrajectoryPoint p;
  p.positions({0.1, 0.2});
  p.time_from_start().sec(1);
  p.time_from_start().nanosec(5);
  t.points({p, p});
  const MsgValue tv = schema_of("trajectory_msgs/msg/JointTrajectory")
                          .decode(bag::to_cdr<trajectory_msgs::msg::JointTrajectoryPubSubType>(t));
  EXPECT_EQ(tv.field("points").list().size(), 2u);
  EXPECT_EQ(tv.field("points").at(1).field("positions").numbers(), p.positions());
  EXPECT_EQ(tv.field("points").at(1).field("time_from_start").field("nanosec").number(), 5);
}

TEST(Ros2MsgCdr, ActuatorSafetyWithMixedAlignmentDecodes) {
  rehab_msgs::msg::ActuatorSafety m;
  m.node("actuator_bridge");
  m.period(123456789012ull);
  m.state(3);
  m.state_name("tracking");
  m.estop_latched(true);
  m.stops(2);
  m.last_rearm_accepted(true);
  m.last_rearm_reason("released");
  m.deadline_stop_latency_s(0.0125);
  m.command_position({0.5, 0.25});
  m.limited({0, 3});
  const MsgValue v = schema_of("rehab_msgs/msg/ActuatorSafety")
                         .decode(bag::to_cdr<rehab_msgs::msg::ActuatorSafetyPubSubType>(m));
  EXPECT_EQ(v.field("period").unsigned_value(), 123456789012ull);
  EXPECT_EQ(v.field("state_name").text(), "tracking");
  EXPECT_EQ(v.field("estop_latched").number(), 1);
  EXPECT_EQ(v.field("stops").number(), 2);
  EXPECT_EQ(v.field("last_rearm_reason").text(), "released");
  EXPECT_EQ(v.field("deadline_stop_latency_s").number(), 0.0125);
  EXPECT_EQ(v.field("command_position").numbers(), m.command_position());
  EXPECT_EQ(v.field("limited").numbers(), (std::vector<double>{0, 3}));
}

TEST(Ros2MsgCdr, TruncatedAndUnknownAreErrors) {
  sensor_msgs::msg::JointState m;
  m.name({"a"});
  auto cdr = bag::to_cdr<sensor_msgs::msg::JointStatePubSubType>(m);
  cdr.resize(cdr.size() - 6);
  EXPECT_THROW((void)schema_of("sensor_msgs/msg/JointState").decode(cdr), std::runtime_error);
  EXPECT_THROW((void)Ros2MsgSchema::parse("a/B", "c/D x\n"), std::runtime_error);
  const Ros2MsgSchema fixed = Ros2MsgSchema::parse("a/B", "uint8 K=3\nint16[2] pair\nstring<=8 s\n");
  const MsgValue v = fixed.decode({0, 1, 0, 0, 0xff, 0xff, 2, 0, 2, 0, 0, 0, 'x', 0});
  EXPECT_EQ(v.field("pair").numbers(), (std::vector<double>{-1, 2}));
  EXPECT_EQ(v.field("s").text(), "x");
}

}  // namespace
}  // namespace rehab::console::test
