#include "rehab/bag/rig_bag.hpp"

#include <cmath>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <limits>
#include <map>
#include <sstream>

#include "rehab/components/messages.hpp"
#include "rehab/core/units.hpp"
#include "sensor_msgs/msg/ImuPubSubTypes.h"

namespace rehab::bag {

namespace rc = rehab::components;
namespace dds = eprosima::fastdds::dds;

namespace {

template <class Msg, class PubSubType>
class CdrReader final : public Endpoint {
 public:
  CdrReader(rc::Participant& p, const rc::TopicSpec& spec, CdrSink sink)
      : reader_(p, spec, [sink = std::move(sink)](Msg&& m) {
          std::string frame_id = m.header().frame_id();
          sink(to_cdr<PubSubType>(m), std::move(frame_id));
        }) {}
  int matched() const override { return reader_.matched(); }
  std::uint64_t lost() const override { return reader_.lost(); }

 private:
  rc::Reader<Msg, PubSubType> reader_;
};

template <class Msg, class PubSubType>
class CdrWriter final : public CdrPublisher {
 public:
  CdrWriter(rc::Participant& p, const rc::TopicSpec& spec) : writer_(p, spec) {}
  int matched() const override { return writer_.matched(); }
  bool publish(const std::vector<std::uint8_t>& cdr, const std::string& where) override {
    Msg msg = from_cdr<PubSubType, Msg>(cdr, where);
    return writer_.write(msg);
  }
  bool wait_for_acknowledgments(double seconds) override { return writer_.wait_for_acknowledgments(seconds); }

 private:
  rc::Writer<Msg, PubSubType> writer_;
};

template <class Msg, class PubSubType>
CdrType cdr_type_of(const std::string& ros_name) {
  return {ros_name,
          [](rc::Participant& p, const rc::TopicSpec& spec, CdrSink sink) -> std::unique_ptr<Endpoint> {
            return std::make_unique<CdrReader<Msg, PubSubType>>(p, spec, std::move(sink));
          },
          [](rc::Participant& p, const rc::TopicSpec& spec) -> std::unique_ptr<CdrPublisher> {
            return std::make_unique<CdrWriter<Msg, PubSubType>>(p, spec);
          },
          [](const std::vector<std::uint8_t>& cdr, const std::string& where) {
            (void)from_cdr<PubSubType, Msg>(cdr, where);
          }};
}

struct CdrTypeTable {
  std::vector<CdrType> types;
  template <class Msg, class PubSubType>
  void add(const std::string& ros_name) {
    types.push_back(cdr_type_of<Msg, PubSubType>(ros_name));
  }
};

const std::vector<CdrType>& cdr_types() {
  static const std::vector<CdrType> types = [] {
    CdrTypeTable table;
    for_each_rig_type(table);
    // No rig topic's type, but bags hold it: the wearable IMUs of rehab imu synth and of ROS 2 drivers,
    // which rehab play publishes for the sensor bridge's source.kind imu (docs/IMU.md).
    table.add<sensor_msgs::msg::Imu, sensor_msgs::msg::ImuPubSubType>("sensor_msgs/msg/Imu");
    return table.types;
  }();
  return types;
}

// rosbag2 Humble's rendering of an infinite duration (rmw's RMW_DURATION_INFINITE as sec/nsec).
std::string duration_yaml(const eprosima::fastrtps::Duration_t& d, const std::string& indent) {
  const bool infinite = d == eprosima::fastrtps::c_TimeInfinite;
  const std::string sec = infinite ? "9223372036" : std::to_string(d.seconds);
  const std::string nsec = infinite ? "854775807" : std::to_string(d.nanosec);
  return indent + "  sec: " + sec + "\n" + indent + "  nsec: " + nsec + "\n";
}

}  // namespace

const CdrType* find_cdr_type(const std::string& ros_name) {
  for (const CdrType& t : cdr_types())
    if (t.ros_name == ros_name) return &t;
  return nullptr;
}

std::string known_cdr_type_names() {
  std::string s;
  for (const CdrType& t : cdr_types()) s += (s.empty() ? "" : ", ") + t.ros_name;
  return s;
}

std::string ros_topic_name(const std::string& dds_name) {
  return rc::ros_topic_name_of(dds_name).value_or(dds_name);
}

std::string dds_topic_name(const std::string& ros_name) {
  return ros_name.compare(0, 1, "/") == 0 ? "rt" + ros_name : ros_name;
}

const rc::RigTopic* find_rig_topic(const std::string& name) {
  const std::string dds_name = name.compare(0, 3, "rt/") == 0 ? name : dds_topic_name(name);
  for (const rc::RigTopic& t : rc::rig_topics())
    if (t.spec->name == dds_name) return &t;
  return nullptr;
}

rc::TopicSpec recorder_spec(const rc::TopicSpec& spec) {
  rc::TopicSpec out = spec;
  if (spec.writer_profile == "rehab_stream_writer" || spec.writer_profile == "rehab_setpoint_writer")
    out.reader_profile = kRecorderReaderProfile;
  else if (spec.writer_profile == "rehab_diag_writer")
    out.reader_profile = kRecorderDiagnosticsReaderProfile;
  return out;
}

std::string offered_qos_yaml(rc::Participant& participant, const rc::TopicSpec& spec) {
  dds::DataWriterQos qos;
  if (participant.publisher()->get_datawriter_qos_from_profile(spec.writer_profile, qos) !=
      ReturnCode_t::RETCODE_OK)
    throw rc::DdsError("writer profile '" + spec.writer_profile + "' of " + spec.name +
                       " is not in the loaded QoS profiles file");
  // rmw enums as rosbag2 Humble writes them: history 1 keep last / 2 keep all; reliability 1 reliable /
  // 2 best effort; durability 1 transient local / 2 volatile; liveliness 1 automatic / 3 manual by topic.
  std::ostringstream y;
  y << "- history: " << (qos.history().kind == dds::KEEP_ALL_HISTORY_QOS ? 2 : 1) << "\n"
    << "  depth: " << qos.history().depth << "\n"
    << "  reliability: " << (qos.reliability().kind == dds::RELIABLE_RELIABILITY_QOS ? 1 : 2) << "\n"
    << "  durability: " << (qos.durability().kind == dds::VOLATILE_DURABILITY_QOS ? 2 : 1) << "\n"
    << "  deadline:\n"
    << duration_yaml(qos.deadline().period, "  ") << "  lifespan:\n"
    << duration_yaml(qos.lifespan().duration, "  ")
    << "  liveliness: " << (qos.liveliness().kind == dds::AUTOMATIC_LIVELINESS_QOS ? 1 : 3) << "\n"
    << "  liveliness_lease_duration:\n"
    << duration_yaml(qos.liveliness().lease_duration, "  ") << "  avoid_ros_namespace_conventions: false";
  return y.str();
}

std::vector<std::uint8_t> degrees_message_in_radians(const std::string& ros_type,
                                                     const std::vector<std::uint8_t>& cdr,
                                                     const std::string& where) {
  const auto in_radians = [](std::vector<double>& v) {
    for (double& x : v) x = deg_to_rad(x);
  };
  if (ros_type == "sensor_msgs/msg/JointState") {
    using T = sensor_msgs::msg::JointStatePubSubType;
    auto m = from_cdr<T, sensor_msgs::msg::JointState>(cdr, where);
    in_radians(m.position());
    in_radians(m.velocity());
    return to_cdr<T>(m);
  }
  if (ros_type == "trajectory_msgs/msg/JointTrajectory") {
    using T = trajectory_msgs::msg::JointTrajectoryPubSubType;
    auto m = from_cdr<T, trajectory_msgs::msg::JointTrajectory>(cdr, where);
    for (auto& point : m.points()) {
      in_radians(point.positions());
      in_radians(point.velocities());
      in_radians(point.accelerations());
    }
    return to_cdr<T>(m);
  }
  if (ros_type == "rehab_msgs/msg/ActuatorSafety") {
    using T = rehab_msgs::msg::ActuatorSafetyPubSubType;
    auto m = from_cdr<T, rehab_msgs::msg::ActuatorSafety>(cdr, where);
    in_radians(m.command_position());
    in_radians(m.command_velocity());
    in_radians(m.command_acceleration());
    return to_cdr<T>(m);
  }
  return cdr;
}

// ---- the Trial of a session bag --------------------------------------------------------------------------

namespace {

using JointState = sensor_msgs::msg::JointState;
using JointStateType = sensor_msgs::msg::JointStatePubSubType;

struct Stream {
  std::string topic;
  std::map<std::uint64_t, JointState> by_seq;
};

// Every message of `topic`, decoded, keyed by its seq; duplicates and unnumbered samples are errors, ends of
// stream (messages.hpp) are skipped.
Stream read_stream(const BagReader& bag, const std::vector<Message>& all, const std::string& topic) {
  Stream s{topic, {}};
  const TopicInfo* info = bag.topic(topic);
  if (info == nullptr) return s;
  const std::string& db = bag.info().db_file;
  require(info->type == "sensor_msgs/msg/JointState",
          db + ": topic " + topic + " is " + info->type + ", not sensor_msgs/msg/JointState");
  std::size_t k = 0;
  for (const Message& m : all) {
    if (m.topic_id != info->id) continue;
    const std::string where = db + ": " + topic + " message " + std::to_string(k++);
    JointState js = from_cdr<JointStateType, JointState>(m.data, where);
    if (rc::is_end_of_stream(js)) continue;  // the stream's normal end: no sample
    const auto seq = rc::parse_seq_frame_id(js.header().frame_id());
    require(seq.has_value(), where + ": header.frame_id '" + js.header().frame_id() + "' is not seq=<n>");
    require(s.by_seq.count(*seq) == 0, where + ": seq " + std::to_string(*seq) + " recorded twice");
    s.by_seq.emplace(*seq, std::move(js));
  }
  return s;
}

// "right_shoulder_flexion" with side "right" and joint "shoulder_flexion": the side, or "" when it is not.
std::string side_of(const std::string& name, const std::string& joint) {
  for (const char* side : {"right", "left"})
    if (name == std::string(side) + "_" + joint) return side;
  return "";
}

}  // namespace

SessionTrial session_trial(const BagReader& bag) {
  const std::string& db = bag.info().db_file;
  const std::vector<Message> all = bag.messages();
  const Stream arm = read_stream(bag, all, "/rehab/arm/joint_states");
  const Stream leg = read_stream(bag, all, "/rehab/leg/joint_states");
  require(!arm.by_seq.empty(), db + ": no /rehab/arm/joint_states samples: not a bag of a session");
  require(
      !leg.by_seq.empty(),
      db + ": no /rehab/leg/joint_states samples (record a sensor bridge replaying with replay.publish_leg)");
  const std::uint64_t first = arm.by_seq.begin()->first, last = arm.by_seq.rbegin()->first;
  const std::uint64_t missing = last - first + 1 - arm.by_seq.size();
  require(missing == 0, db + ": /rehab/arm/joint_states lacks " + std::to_string(missing) +
                            " samples between seq " + std::to_string(first) + " and " + std::to_string(last) +
                            ": the recording lost samples");

  SessionTrial out;
  out.angles_via_radians = bag.info().angle_unit == "rad";
  const auto to_deg = [radians = out.angles_via_radians](double v) { return radians ? rad_to_deg(v) : v; };
  Trial& t = out.trial;
  t.name = bag.info().dir;
  t.source_format = "bag";
  std::string arm_side;
  double t0 = 0.0;
  for (const auto& [seq, js] : arm.by_seq) {
    const std::string where = db + ": /rehab/arm/joint_states seq " + std::to_string(seq);
    require(js.name().size() == 2 && js.position().size() == 2,
            where + ": expected 2 joints (shoulder, elbow) with positions");
    const std::string side = side_of(js.name()[0], "shoulder_flexion");
    require(!side.empty() && side_of(js.name()[1], "elbow_flexion") == side,
            where + ": joint names '" + js.name()[0] + "', '" + js.name()[1] +
                "' are not <side>_shoulder_flexion, <side>_elbow_flexion");
    if (arm_side.empty()) {
      arm_side = side;
      t0 = rc::to_seconds(js.header().stamp());
      t.start_time_s = t0;
    }
    require(side == arm_side, where + ": the arm changes side (" + arm_side + " -> " + side + ")");
    const auto l = leg.by_seq.find(seq);
    require(l != leg.by_seq.end(),
            db + ": /rehab/leg/joint_states has no sample for arm seq " + std::to_string(seq));
    const JointState& lj = l->second;
    const std::string leg_side = arm_side == "right" ? "left" : "right";
    require(lj.name().size() == 2 && lj.position().size() == 2 &&
                side_of(lj.name()[0], "hip_flexion") == leg_side &&
                side_of(lj.name()[1], "knee_flexion") == leg_side,
            db + ": /rehab/leg/joint_states seq " + std::to_string(seq) + ": expected " + leg_side +
                "_hip_flexion, " + leg_side + "_knee_flexion with positions (the leg opposite the " +
                arm_side + " arm)");
    require(rc::to_seconds(lj.header().stamp()) == rc::to_seconds(js.header().stamp()),
            db + ": seq " + std::to_string(seq) + ": the leg sample's stamp differs from the arm sample's");
    const double time = rc::to_seconds(js.header().stamp());
    t.time_s.push_back(t0 == 0.0 ? time : time - t0);
    t.angle(Channel::kShoulder).push_back(to_deg(js.position()[0]));
    t.angle(Channel::kElbow).push_back(to_deg(js.position()[1]));
    t.angle(Channel::kHip).push_back(to_deg(lj.position()[0]));
    t.angle(Channel::kKnee).push_back(to_deg(lj.position()[1]));
  }
  t.side = arm_side == "right" ? Side::kRightArmLeftLeg : Side::kLeftArmRightLeg;
  require(t.size() >= 2, db + ": fewer than 2 arm samples");
  // The rate from the whole-nanosecond period, so a 100 Hz stream reads back as exactly 100 Hz (the trial
  // file's rate, which the scorer's interpolation uses); validate() then checks the times are uniform.
  const auto stamp_ns = [](const JointState& js) {
    return static_cast<long long>(js.header().stamp().sec()) * 1000000000LL +
           static_cast<long long>(js.header().stamp().nanosec());
  };
  const long long span_ns = stamp_ns(arm.by_seq.rbegin()->second) - stamp_ns(arm.by_seq.begin()->second);
  require(span_ns > 0, db + ": the arm samples' stamps do not increase");
  const double period_ns = std::round(static_cast<double>(span_ns) / static_cast<double>(t.size() - 1));
  t.rate_hz = 1e9 / period_ns;
  // The scorer needs a uniform grid (validate() below, a millionth of a period). The sensor bridge's trial
  // replay stamps the file's grid; a session fed over UDP carries the sender's clock, which is not on one:
  // name the first sample off the grid and why, rather than validate()'s trial-relative index.
  {
    std::size_t i = 0;
    for (const auto& [seq, js] : arm.by_seq) {
      const double expected = static_cast<double>(i) / t.rate_hz, got = t.time_s[i];
      const double tolerance = 1e-6 / t.rate_hz + 8.0 * std::numeric_limits<double>::epsilon() * expected;
      require(std::abs(got - expected) <= tolerance,
              db + ": /rehab/arm/joint_states seq " + std::to_string(seq) + ": stamp " + std::to_string(got) +
                  " s after the first is off the uniform " + std::to_string(t.rate_hz) +
                  " Hz grid (expected " + std::to_string(expected) +
                  " s): evaluate needs the uniform stamps of a trial replay; a session fed over UDP carries "
                  "the sender's clock (docs/CLI.md \"evaluate BAG\")");
      ++i;
    }
  }
  validate(t);

  const Stream sp = read_stream(bag, all, "/rehab/leg/setpoints");
  if (!sp.by_seq.empty()) {
    std::vector<LegSetpoint> setpoints;
    std::size_t i = 0;
    for (const auto& [seq, js] : arm.by_seq) {
      const auto s = sp.by_seq.find(seq);
      require(s != sp.by_seq.end(), db + ": /rehab/leg/setpoints has no setpoint for arm seq " +
                                        std::to_string(seq) +
                                        " (the mapper's output was not recorded whole)");
      LegSetpoint p;
      p.t = t.time_s[i++];
      p.valid = !s->second.position().empty();
      require(!p.valid || s->second.position().size() == 2,
              db + ": /rehab/leg/setpoints seq " + std::to_string(seq) + ": expected 0 or 2 positions");
      if (p.valid) {
        p.status = MapperStatus::kPlaying;
        p.hip_deg = to_deg(s->second.position()[0]);
        p.knee_deg = to_deg(s->second.position()[1]);
      }
      setpoints.push_back(p);
    }
    out.setpoints = std::move(setpoints);
  }
  return out;
}

}  // namespace rehab::bag
