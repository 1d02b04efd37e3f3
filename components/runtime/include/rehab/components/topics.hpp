// Every topic of the component set, with the XML profiles its writers and readers use. The table in
// docs/TOPICS.md is this file in prose; change both together. Names are DDS names: a ROS 2 topic
// /rehab/arm/joint_states is "rt/rehab/arm/joint_states" on the wire.
#pragma once

#include <string>
#include <vector>

namespace rehab::components {

struct TopicSpec {
  std::string name;            // DDS topic name, "rt/" + ROS 2 name
  std::string writer_profile;  // <data_writer> profile in qos_profiles.xml
  std::string reader_profile;  // <data_reader> profile
};

namespace topics {
inline const TopicSpec kArmJointStates{"rt/rehab/arm/joint_states", "rehab_stream_writer",
                                       "rehab_stream_reader"};
inline const TopicSpec kLegJointStates{"rt/rehab/leg/joint_states", "rehab_stream_writer",
                                       "rehab_stream_reader"};
// The patient's healthy pair (other arm, healthy leg) for self-calibration sessions: a sample stream.
inline const TopicSpec kHealthyJointStates{"rt/rehab/healthy/joint_states", "rehab_stream_writer",
                                           "rehab_stream_reader"};
// Setpoints: the stream profiles plus a DDS deadline and liveliness lease the actuator bridge watches.
inline const TopicSpec kLegSetpoints{"rt/rehab/leg/setpoints", "rehab_setpoint_writer",
                                     "rehab_setpoint_reader"};
inline const TopicSpec kRestoredCycle{"rt/rehab/leg/restored_cycle", "rehab_latched_writer",
                                      "rehab_latched_reader"};
inline const TopicSpec kActuatorJointStates{"rt/rehab/actuator/joint_states", "rehab_stream_writer",
                                            "rehab_stream_reader"};
inline const TopicSpec kActuatorSafety{"rt/rehab/actuator/safety", "rehab_stream_writer",
                                       "rehab_stream_reader"};
inline const TopicSpec kCalibrationModel{"rt/rehab/calibration/model", "rehab_latched_writer",
                                         "rehab_latched_reader"};
inline const TopicSpec kLifecycleCommand{"rt/rehab/lifecycle/command", "rehab_command_writer",
                                         "rehab_command_reader"};
inline const TopicSpec kDiagnostics{"rt/diagnostics", "rehab_diag_writer", "rehab_diag_reader"};
}  // namespace topics

// Benchmark topics, not rig topics (rehab-dds-pingpong, docs/BENCHMARKS.md): a sample stream's profiles.
namespace bench_topics {
inline const TopicSpec kPing{"rt/rehab/bench/ping", "rehab_stream_writer", "rehab_stream_reader"};
inline const TopicSpec kPong{"rt/rehab/bench/pong", "rehab_stream_writer", "rehab_stream_reader"};
}  // namespace bench_topics

// The rig's topics with their ROS 2 type names (docs/TOPICS.md table): for tools that take a topic by name.
struct RigTopic {
  const TopicSpec* spec;
  std::string ros_type;  // sensor_msgs/msg/JointState
};
inline const std::vector<RigTopic>& rig_topics() {
  static const std::vector<RigTopic> list{
      {&topics::kArmJointStates, "sensor_msgs/msg/JointState"},
      {&topics::kLegJointStates, "sensor_msgs/msg/JointState"},
      {&topics::kHealthyJointStates, "sensor_msgs/msg/JointState"},
      {&topics::kLegSetpoints, "sensor_msgs/msg/JointState"},
      {&topics::kRestoredCycle, "trajectory_msgs/msg/JointTrajectory"},
      {&topics::kActuatorJointStates, "sensor_msgs/msg/JointState"},
      {&topics::kActuatorSafety, "rehab_msgs/msg/ActuatorSafety"},
      {&topics::kLifecycleCommand, "rehab_msgs/msg/LifecycleCommand"},
      {&topics::kDiagnostics, "diagnostic_msgs/msg/DiagnosticArray"},
      {&topics::kCalibrationModel, "rehab_msgs/msg/CalibrationModel"},
  };
  return list;
}

}  // namespace rehab::components
