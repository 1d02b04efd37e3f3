// rehab-sensor-bridge: the rig's sensor stream, from one of four sources (parameter source.kind):
//   file  replays a recorded trial (any importer format: .c3d .bvh .amc .csv) in real time or at --speed
//         times real time, optionally --loop'ed;
//   udp   receives live samples from a motion-capture / IMU computer as datagrams (docs/UDP.md) and
//         publishes each valid one as it arrives, at the source's rate;
//   imu   subscribes to wearable IMUs (sensor_msgs/msg/Imu, one topic per segment: a ROS 2 driver or
//         `rehab play` of an IMU bag) and computes the joint angles online (imu_source.hpp, docs/IMU.md);
//   mvn   receives the Xsens MVN real-time stream over UDP (mvn_source.hpp, docs/IMU.md).
//
//   rehab-sensor-bridge --file data/bandai-namco-2/dataset-2_walk_normal_008.bvh --speed 4
//   rehab-sensor-bridge --source udp --param udp.bind_address=0.0.0.0 --param udp.port=7311
//   rehab-sensor-bridge --source imu --param imu.calibration=out/imu_cal.yaml
//   rehab-sensor-bridge --source mvn --param mvn.bind_address=0.0.0.0 --param mvn.port=9763
//
// Publishes rt/rehab/arm/joint_states (driving arm: shoulder, elbow) and, with replay.publish_leg
// (calibration sessions), rt/rehab/leg/joint_states (driven leg: hip, knee): one sensor_msgs/JointState per
// sample, header.stamp = time since the source's first sample, header.frame_id = "seq=<n>" (docs/TOPICS.md).
// With replay.publish_healthy (self-calibration sessions, file source), also rt/rehab/healthy/joint_states:
// the patient's healthy pair, the other arm and the healthy leg (for right-arm-left-leg: left shoulder and
// elbow, right hip and knee, in that order), read from the same file with the opposite side, one message per
// sample with the arm sample's stamp and seq.
// Every sample of any source goes through the one SampleValidator (sample_validator.hpp): refusals are
// counted by reason on rt/diagnostics; missing samples (mocap gaps) travel as NaN, as the offline evaluator
// sees them, and so do values outside their plausible range.
// Each source is its own file behind one seam (source.hpp: file_source, udp_source, imu_source,
// mvn_source); this file is the bridge they share: parameters, the validator, stamping, the writers.
#include "sensor_bridge_component.hpp"

#include <iostream>
#include <memory>
#include <optional>
#include <set>

#include "file_source.hpp"
#include "imu_source.hpp"
#include "imu_source_params.hpp"
#include "mvn_source.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/load.hpp"
#include "sample_validator.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "source.hpp"
#include "udp_source.hpp"

namespace rehab::components {
namespace {

using JointStateWriter = Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;

std::string side_prefix(bool right) { return right ? "right_" : "left_"; }

class SensorBridge final : public Component, private SourceSink {
 public:
  SensorBridge(Node& node, Params& p) : node_(node) {
    source_kind_ = p.get_string("source.kind", "file");
    require(source_kind_ == "file" || source_kind_ == "udp" || source_kind_ == "imu" || source_kind_ == "mvn",
            "parameter 'source.kind': '" + source_kind_ + "' is not file, udp, imu or mvn");
    publish_leg_ = p.get_bool("replay.publish_leg", false);
    publish_healthy_ = p.get_bool("replay.publish_healthy", false);
    const std::string side = p.get_string("replay.side", "right-arm-left-leg");
    const auto parsed = parse_side(side);
    require(parsed.has_value(),
            "parameter 'replay.side': '" + side + "' is not right-arm-left-leg or left-arm-right-leg");
    io::LoadOptions load;
    load.side = *parsed;
    side_ = *parsed;
    load.rate_hz = p.get_double("replay.rate_hz", 100.0, 0.0, 10000.0);
    min_subscribers_ = static_cast<int>(p.get_int("replay.min_subscribers", 0, 0, 1000));
    // -1: as many as the arm stream (a calibration session listens to both).
    min_leg_subscribers_ = static_cast<int>(p.get_int("replay.min_leg_subscribers", -1, -1, 1000));
    if (min_leg_subscribers_ < 0) min_leg_subscribers_ = min_subscribers_;
    // -1: as many as the arm stream (a self-calibration session listens to both).
    min_healthy_subscribers_ = static_cast<int>(p.get_int("replay.min_healthy_subscribers", -1, -1, 1000));
    if (min_healthy_subscribers_ < 0) min_healthy_subscribers_ = min_subscribers_;
    // Every source's parameters are read (declared) whatever the source; the chosen one's are checked.
    FileSourceParams file = read_file_source_params(p);
    UdpSourceParams udp = read_udp_source_params(p);
    ImuSourceParams imu = read_imu_source_params(p, side_, publish_leg_, source_kind_ == "imu");
    MvnSourceParams mvn = read_mvn_source_params(p, source_kind_ == "mvn");
    ranges_ = read_channel_ranges(p);
    limits_ = read_validator_limits(p);
    if (source_kind_ == "file")
      require(!file.file.empty(), "no trial to replay: give --file FILE (parameter replay.file)");
    else
      require(file.file.empty(), "parameter replay.file ('" + file.file + "') is set but source.kind is " +
                                     source_kind_ + ": give one source, not both");
    require(
        !publish_healthy_ || source_kind_ == "file",
        "parameter replay.publish_healthy: the UDP sample datagram (docs/UDP.md) and the IMU set carry no "
        "healthy pair; stream it from a file (source.kind file)");
    if (source_kind_ == "file")
      source_ = std::make_unique<FileSource>(node, std::move(file), load, publish_leg_, publish_healthy_);
    else if (source_kind_ == "udp")
      source_ = std::make_unique<UdpSource>(node, std::move(udp), publish_leg_);
    else if (source_kind_ == "imu")
      source_ = std::make_unique<ImuSource>(node, std::move(imu), side_, publish_leg_);
    else
      source_ = std::make_unique<MvnSource>(node, std::move(mvn), side_, publish_leg_);
  }

  ~SensorBridge() override { source_->cleanup(); }

  void on_configure() override {
    auto validator = std::make_unique<SampleValidator>(ranges_, limits_);
    auto arm = std::make_unique<JointStateWriter>(node_.participant(), topics::kArmJointStates);
    std::unique_ptr<JointStateWriter> leg;
    if (publish_leg_) leg = std::make_unique<JointStateWriter>(node_.participant(), topics::kLegJointStates);
    std::unique_ptr<JointStateWriter> healthy_writer;
    if (publish_healthy_)
      healthy_writer = std::make_unique<JointStateWriter>(node_.participant(), topics::kHealthyJointStates);
    validator_ = std::move(validator);
    arm_ = std::move(arm);
    leg_ = std::move(leg);
    healthy_writer_ = std::move(healthy_writer);
    const bool right_arm = side_ == Side::kRightArmLeftLeg;
    arm_names_ = {side_prefix(right_arm) + "shoulder_flexion", side_prefix(right_arm) + "elbow_flexion"};
    leg_names_ = {side_prefix(!right_arm) + "hip_flexion", side_prefix(!right_arm) + "knee_flexion"};
    healthy_names_ = healthy_joint_names(side_);
    seq_ = 0;
    has_origin_ = false;
    forced_origin_.reset();
    logged_.clear();
    // The source last: what it opens (a file validated whole, a socket, readers, a calibration) may be
    // refused with an InputError naming the parameter or file, and the node exits 2.
    source_->configure(*this);
  }

  void on_activate() override { source_->activate(Clock::now()); }

  void on_cleanup() override {
    source_->cleanup();
    if (arm_ && arm_->matched() > 0 && !arm_->wait_for_acknowledgments(2.0))
      std::cerr << "rehab-sensor-bridge: warning: not every arm sample was acknowledged before cleanup\n";
    if (leg_ && leg_->matched() > 0 && !leg_->wait_for_acknowledgments(2.0))
      std::cerr << "rehab-sensor-bridge: warning: not every leg sample was acknowledged before cleanup\n";
    if (healthy_writer_ && healthy_writer_->matched() > 0 && !healthy_writer_->wait_for_acknowledgments(2.0))
      std::cerr << "rehab-sensor-bridge: warning: not every healthy-pair sample was acknowledged before "
                   "cleanup\n";
    arm_.reset();
    leg_.reset();
    healthy_writer_.reset();
  }

  Clock::time_point on_tick(Clock::time_point now) override { return source_->tick(now); }

  void on_deactivate() override {
    // File: resume from the next sample on re-activation, re-anchored to the wall clock then. The others:
    // what arrives while inactive is dropped (counted). Either way the stream ends here, normally.
    end_stream();
    source_->deactivate();
  }

  void diagnose(Diagnosis& d) override {
    d.add("source", source_kind_);
    source_->diagnose(d);
    d.add("samples_published", seq_);
    d.add("ends_of_stream", ends_);
    if (validator_) {
      const SampleCounts& c = validator_->counts();
      for (const auto& [key, value] : c.named()) d.add(key, value);
      if (c.refused_total() > 0) d.raise(1, "samples refused (counted by reason)");
      if (c.values_out_of_range > 0) d.raise(1, "values outside their plausible range sent as NaN");
    }
    d.add("bad_stamps", bad_stamps_);
    d.add("arm_subscribers", std::to_string(arm_ ? arm_->matched() : 0));
    if (leg_) d.add("leg_subscribers", std::to_string(leg_->matched()));
    if (healthy_writer_) d.add("healthy_subscribers", std::to_string(healthy_writer_->matched()));
    const std::uint64_t failures = (arm_ ? arm_->failures() : 0) + (leg_ ? leg_->failures() : 0) +
                                   (healthy_writer_ ? healthy_writer_->failures() : 0);
    d.add("write_failures", failures);
    if (failures > 0) d.raise(2, "writes failed");
    if (bad_stamps_ > 0) d.raise(2, "samples whose time cannot be stamped were skipped");
    source_->diagnose_last(d);
  }

 private:
  // ---- SourceSink: what every source hands its samples to.
  bool subscribers_matched() const override {
    return arm_->matched() >= min_subscribers_ && (!leg_ || leg_->matched() >= min_leg_subscribers_) &&
           (!healthy_writer_ || healthy_writer_->matched() >= min_healthy_subscribers_);
  }

  void count_malformed(udp::DecodeError error) override {
    if (validator_) validator_->count_malformed(error);
  }

  void set_origin(std::int64_t ns) override { forced_origin_ = ns; }

  void log_once(const std::string& what) override {
    if (logged_.insert(what.substr(0, what.find(','))).second)
      std::cerr << "rehab-sensor-bridge: refusing " << what << "; further ones are counted on diagnostics\n";
  }

  // The end of the stream (messages.hpp), once per stream, on every stream published, with the stamp of
  // its last sample.
  void end_stream() override {
    if (!streaming_ || !arm_) return;
    streaming_ = false;
    ++ends_;
    sensor_msgs::msg::JointState end = end_of_stream_message(last_stamp_);
    (void)arm_->write(end);
    if (leg_) (void)leg_->write(end);
    if (healthy_writer_) (void)healthy_writer_->write(end);
  }

  // Validate, stamp, publish.
  void offer(const SourceSample& sample) override {
    if (!validator_ || !arm_) return;  // queued before a cleanup
    SourceSample s = sample;
    switch (validator_->review(s)) {
      case SampleVerdict::kAccept:
        break;
      case SampleVerdict::kDuplicate:
        log_once("duplicate sample, seq " + std::to_string(s.seq));
        return;
      case SampleVerdict::kOutOfOrder:
        log_once("out-of-order sample, seq " + std::to_string(s.seq));
        return;
      case SampleVerdict::kTimeNotIncreasing:
        log_once("sample whose time does not increase, seq " + std::to_string(s.seq));
        return;
    }
    // Stamps count from the stream's first sample; a restarted sender (new stream id, or a resync:
    // SampleValidator counts either as a restart) starts them over, which subscribers take as a new trial
    // (the mapper resets on a stamp that does not increase).
    const std::uint64_t restarts = validator_->counts().source_restarts;
    if (!has_origin_ || restarts != origin_restarts_) {
      has_origin_ = true;
      origin_restarts_ = restarts;
      // The imu source's stamps count from its first sample set, before the N-pose's end it publishes from.
      origin_ns_ = forced_origin_ ? *forced_origin_ : s.time_ns;
    }
    const std::optional<std::int64_t> since_origin = elapsed_ns(s.time_ns, origin_ns_);
    const auto stamp = since_origin ? stamp_from_ns(*since_origin) : std::nullopt;
    if (!stamp) {
      log_once("sample whose time cannot be stamped, seq " + std::to_string(s.seq));
      ++bad_stamps_;
      return;
    }
    sensor_msgs::msg::JointState msg;
    msg.header().stamp(*stamp);
    msg.header().frame_id(seq_frame_id(seq_));
    msg.name(arm_names_);
    msg.position({deg_to_wire(s.angles_deg[0]), deg_to_wire(s.angles_deg[1])});
    // A failure is counted by the writer and raised on diagnostics; the sequence number still advances so
    // that subscribers see the gap.
    (void)arm_->write(msg);
    if (leg_) {
      msg.name(leg_names_);
      msg.position({deg_to_wire(s.angles_deg[2]), deg_to_wire(s.angles_deg[3])});
      (void)leg_->write(msg);
    }
    if (healthy_writer_) {
      msg.name(healthy_names_);
      msg.position({deg_to_wire(s.healthy_deg[0]), deg_to_wire(s.healthy_deg[1]),
                    deg_to_wire(s.healthy_deg[2]), deg_to_wire(s.healthy_deg[3])});
      (void)healthy_writer_->write(msg);
    }
    ++seq_;
    streaming_ = true;
    last_stamp_ = *stamp;
  }

  Node& node_;
  std::string source_kind_;
  Side side_ = Side::kRightArmLeftLeg;
  bool publish_leg_ = false;
  bool publish_healthy_ = false;
  int min_subscribers_ = 0;
  int min_leg_subscribers_ = 0;
  int min_healthy_subscribers_ = 0;
  ChannelRanges ranges_{};
  ValidatorLimits limits_;
  std::unique_ptr<SampleSource> source_;

  std::unique_ptr<SampleValidator> validator_;
  std::unique_ptr<JointStateWriter> arm_, leg_, healthy_writer_;
  std::vector<std::string> arm_names_, leg_names_, healthy_names_;
  std::uint64_t seq_ = 0;
  std::uint64_t bad_stamps_ = 0;
  bool has_origin_ = false;
  std::uint64_t origin_restarts_ = 0;  // the validator's source_restarts when the origin was taken
  std::int64_t origin_ns_ = 0;
  std::optional<std::int64_t> forced_origin_;  // set_origin: the imu source's first set
  bool streaming_ = false;                     // samples published since the last end of stream
  builtin_interfaces::msg::Time last_stamp_;
  std::uint64_t ends_ = 0;
  std::set<std::string> logged_;
};

}  // namespace
}  // namespace rehab::components

namespace rehab::components {

ComponentEntry sensor_bridge_component() {
  NodeSpec spec{
      "sensor_bridge",
      "rehab-sensor-bridge: the rig's arm (and leg) sample stream, replayed from a file, received over UDP "
      "or computed from wearable IMUs",
      {{"--file", "replay.file", "trial to replay (.c3d .bvh .amc .csv)", false},
       {"--speed", "replay.speed", "replay speed, times real time", false},
       {"--loop", "replay.loop", "start over at the end", true},
       {"--source", "source.kind",
        "file (replay.file), udp (live datagrams, docs/UDP.md), imu (IMU topics) or mvn (Xsens MVN stream, "
        "docs/IMU.md)",
        false}}};
  return {std::move(spec), [](Node& node, Params& params) -> std::unique_ptr<Component> {
            return std::make_unique<SensorBridge>(node, params);
          }};
}

}  // namespace rehab::components
