// The ROS 2 message definitions of the rig's types, as `ros2 bag record` embeds them in an MCAP bag's
// schemas (encoding "ros2msg"): the .msg text of the type, then each type it uses, once, after a line of 80
// '=' and "MSG: pkg/Name". The .msg texts are generated at build time from idl/*.idl (tools/idl_to_msg.cpp),
// the one place the types are defined. No DDS.
//
//   const std::string text = rehab::bag::message_definition("sensor_msgs/msg/JointState");  // "" if unknown
#pragma once

#include <string>
#include <vector>

namespace rehab::bag {

struct MessageSpec {
  std::string full_name;                  // sensor_msgs/msg/JointState
  std::string msg_text;                   // its own .msg text, without the types it uses
  std::vector<std::string> dependencies;  // full names of the struct types its fields use
};

// Every struct of idl/*.idl (generated code).
const std::vector<MessageSpec>& idl_message_specs();

// The full definition of `ros_type` ("pkg/msg/Name") as rosbag2 writes it; "" when idl/ has no such type.
std::string message_definition(const std::string& ros_type);

}  // namespace rehab::bag
