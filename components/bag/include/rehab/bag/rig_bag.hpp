// The rig's DDS topics in bags: typed samples <-> the CDR bytes rosbag2 stores, readers and writers that
// carry CDR bytes, topic names (DDS "rt/..." <-> ROS 2 "/..."), the offered QoS as rosbag2 YAML, and the
// Trial (plus the mapper's recorded setpoints) of a bag of a session (docs/FORMATS.md "Bags").
//
//   const rehab::bag::CdrType& type = rehab::bag::cdr_type("sensor_msgs/msg/JointState");
//   auto sub = type.subscribe(participant, spec, [](std::vector<std::uint8_t>&& cdr, std::string&& frame_id)
//   {}); auto pub = type.advertise(participant, spec);  pub->publish(cdr, "bag.db3 message 7");
//
//   rehab::bag::SessionTrial s = rehab::bag::session_trial(rehab::bag::BagReader("out/demo/bag"));
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "rehab/bag/bag.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/topics.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/online_mapper.hpp"
#include "rehab/core/trial.hpp"
#include "rehab_msgs/msg/ActuatorSafetyPubSubTypes.h"
#include "rehab_msgs/msg/CalibrationModelPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace rehab::bag {

// The ONE list of the rig's message types (every ros_type of components::rig_topics() is here; a unit test
// checks it): `visitor.template add<Msg, PubSubType>("pkg/msg/Name")` for each. Record/play (cdr types
// below) and `rehab topic echo|hz` build their tables from it.
template <class Visitor>
void for_each_rig_type(Visitor& visitor) {
  visitor.template add<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>(
      "sensor_msgs/msg/JointState");
  visitor
      .template add<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>(
          "trajectory_msgs/msg/JointTrajectory");
  visitor
      .template add<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType>(
          "diagnostic_msgs/msg/DiagnosticArray");
  visitor.template add<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType>(
      "rehab_msgs/msg/LifecycleCommand");
  visitor.template add<rehab_msgs::msg::CalibrationModel, rehab_msgs::msg::CalibrationModelPubSubType>(
      "rehab_msgs/msg/CalibrationModel");
  visitor.template add<rehab_msgs::msg::ActuatorSafety, rehab_msgs::msg::ActuatorSafetyPubSubType>(
      "rehab_msgs/msg/ActuatorSafety");
}

// Typed sample -> CDR bytes with the encapsulation header (exactly what rosbag2 stores).
template <class PubSubType, class Msg>
std::vector<std::uint8_t> to_cdr(const Msg& msg) {
  PubSubType support;
  Msg copy = msg;  // the generated serializer takes a non-const pointer
  eprosima::fastrtps::rtps::SerializedPayload_t payload(support.getSerializedSizeProvider(&copy)());
  if (!support.serialize(&copy, &payload)) throw std::runtime_error("CDR serialization failed");
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

// CDR bytes -> typed sample; InputError "<where>: ..." for a truncated or malformed payload.
template <class PubSubType, class Msg>
Msg from_cdr(const std::vector<std::uint8_t>& cdr, const std::string& where) {
  const std::string problem = cdr_header_problem(cdr);
  require(problem.empty(), where + ": " + problem);
  PubSubType support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::copy(cdr.begin(), cdr.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(cdr.size());
  Msg msg;
  bool ok = false;
  try {
    ok = support.deserialize(&payload, &msg);
  } catch (const std::exception&) {
    ok = false;
  }
  require(ok, where + ": the CDR payload (" + std::to_string(cdr.size()) + " bytes) is truncated or not a " +
                  support.getName());
  return msg;
}

// An endpoint that lives as long as the handle.
struct Endpoint {
  virtual ~Endpoint() = default;
  virtual int matched() const = 0;
  virtual std::uint64_t lost() const { return 0; }  // samples the middleware reports lost (readers)
};
struct CdrPublisher : Endpoint {
  // Decodes (InputError naming `where` when the bytes are bad) and writes; false when the write failed.
  virtual bool publish(const std::vector<std::uint8_t>& cdr, const std::string& where) = 0;
  virtual bool wait_for_acknowledgments(double seconds) = 0;
};
// Called on a DDS listener thread with each sample's CDR bytes and its header.frame_id.
using CdrSink = std::function<void(std::vector<std::uint8_t>&&, std::string&&)>;

struct CdrType {
  std::string ros_name;  // sensor_msgs/msg/JointState
  std::function<std::unique_ptr<Endpoint>(components::Participant&, const components::TopicSpec&, CdrSink)>
      subscribe;
  std::function<std::unique_ptr<CdrPublisher>(components::Participant&, const components::TopicSpec&)>
      advertise;
  // Decodes and discards: InputError naming `where` when the bytes are not a sample of this type.
  std::function<void(const std::vector<std::uint8_t>&, const std::string&)> check;
};

// The type of `ros_name`, or nullptr; known_cdr_type_names() lists them for messages.
const CdrType* find_cdr_type(const std::string& ros_name);
std::string known_cdr_type_names();

// "rt/rehab/arm/joint_states" or "/rehab/arm/joint_states" -> the rig topic; nullptr when not a rig topic.
const components::RigTopic* find_rig_topic(const std::string& name);
std::string ros_topic_name(const std::string& dds_name);  // "rt/x/y" -> "/x/y"
std::string dds_topic_name(const std::string& ros_name);  // "/x/y" -> "rt/x/y"

// The recorder's reader profile of the sample streams and the setpoints (components/config/qos_profiles.xml):
// transient local, so a writer repairs what it sent before the recorder had matched it back.
inline constexpr const char* kRecorderReaderProfile = "rehab_recorder_reader";
// The recorder's reader of rt/diagnostics: a deeper history (qos_profiles.xml says why).
inline constexpr const char* kRecorderDiagnosticsReaderProfile = "rehab_recorder_diag_reader";
// `spec` as `rehab record` reads it: the topics whose writers keep a history (rehab_stream_writer,
// rehab_setpoint_writer) with kRecorderReaderProfile, rt/diagnostics with kRecorderDiagnosticsReaderProfile;
// every other topic with its own reader profile.
components::TopicSpec recorder_spec(const components::TopicSpec& spec);

// The QoS a writer of `spec` offers (its XML profile), as rosbag2's offered_qos_profiles YAML.
std::string offered_qos_yaml(components::Participant& participant, const components::TopicSpec& spec);

// A message of a bag recorded in degrees (rehab-rig 0.1: BagInfo::angle_unit "deg") as the wire carries it
// now, in radians: JointState position and velocity, JointTrajectory points' positions, velocities and
// accelerations, ActuatorSafety's command_*; a message of any other type is returned as it is. `rehab play`
// of an old bag sends this, so a rig of today never takes degrees for radians. InputError "<where>: ..."
// for a payload that does not decode.
std::vector<std::uint8_t> degrees_message_in_radians(const std::string& ros_type,
                                                     const std::vector<std::uint8_t>& cdr,
                                                     const std::string& where);

// What `rehab evaluate` / `rehab report` take from a session's bag.
struct SessionTrial {
  Trial trial;  // from /rehab/arm/joint_states and /rehab/leg/joint_states, matched by seq
  // The mapper's recorded /rehab/leg/setpoints, one per arm sample of `trial` (same order), when the bag
  // holds them: t from the stamp, valid = non-empty position, hip and knee as sent. source_cycle unknown
  // (-1).
  std::optional<std::vector<LegSetpoint>> setpoints;
  // The bag recorded radians (its marker, BagInfo::angle_unit): every angle above is rad_to_deg of what
  // was on the wire, so an offline replay compared with `setpoints` must make the same trip (deg_via_rad).
  // A bag without the marker (rehab-rig 0.1) holds degrees, taken as they are.
  bool angles_via_radians = false;
};
// InputError naming the bag file and what is missing or inconsistent (gaps, unmatched seq, mixed sides...).
// Angles come out in degrees whatever the bag's unit: by its recorded marker, never guessed from values.
SessionTrial session_trial(const BagReader& bag);

}  // namespace rehab::bag
