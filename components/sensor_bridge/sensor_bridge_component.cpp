// rehab-sensor-bridge: the rig's sensor stream, from one of two sources (parameter source.kind):
//   file  replays a recorded trial (any importer format: .c3d .bvh .amc .csv) in real time or at --speed
//         times real time, optionally --loop'ed;
//   udp   receives live samples from a motion-capture / IMU computer as datagrams (docs/UDP.md) and
//         publishes each valid one as it arrives, at the source's rate.
//
//   rehab-sensor-bridge --file data/bandai-namco-2/dataset-2_walk_normal_008.bvh --speed 4
//   rehab-sensor-bridge --source udp --param udp.bind_address=0.0.0.0 --param udp.port=7311
//
// Publishes rt/rehab/arm/joint_states (driving arm: shoulder, elbow) and, with replay.publish_leg
// (calibration sessions), rt/rehab/leg/joint_states (driven leg: hip, knee): one sensor_msgs/JointState per
// sample, header.stamp = time since the source's first sample, header.frame_id = "seq=<n>" (docs/TOPICS.md).
// With replay.publish_healthy (self-calibration sessions, file source), also rt/rehab/healthy/joint_states:
// the patient's healthy pair, the other arm and the healthy leg (for right-arm-left-leg: left shoulder and
// elbow, right hip and knee, in that order), read from the same file with the opposite side, one message per
// sample with the arm sample's stamp and seq.
// Every sample of either source goes through the one SampleValidator (sample_validator.hpp): refusals are
// counted by reason on rt/diagnostics; missing samples (mocap gaps) travel as NaN, as the offline evaluator
// sees them, and so do values outside their plausible range.
#include "sensor_bridge_component.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/components/udp_datagram.hpp"
#include "rehab/components/udp_socket.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/load.hpp"
#include "sample_validator.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using JointStateWriter = Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;

// How long the receive thread blocks before it looks at its stop flag: bounds the shutdown delay.
constexpr double kReceiveTimeoutS = 0.1;
// After an unexpected receive error, the receive thread waits this long before it tries again.
constexpr std::chrono::milliseconds kReceiveRetryDelay{100};

std::string side_prefix(bool right) { return right ? "right_" : "left_"; }

class SensorBridge final : public Component {
 public:
  SensorBridge(Node& node, Params& p) : node_(node) {
    source_ = p.get_string("source.kind", "file");
    require(source_ == "file" || source_ == "udp",
            "parameter 'source.kind': '" + source_ + "' is not file or udp");
    file_ = p.get_string("replay.file", "");
    speed_ = p.get_double("replay.speed", 1.0, 1e-3, 1000.0);
    loop_ = p.get_bool("replay.loop", false);
    publish_leg_ = p.get_bool("replay.publish_leg", false);
    publish_healthy_ = p.get_bool("replay.publish_healthy", false);
    const std::string side = p.get_string("replay.side", "right-arm-left-leg");
    const auto parsed = parse_side(side);
    require(parsed.has_value(),
            "parameter 'replay.side': '" + side + "' is not right-arm-left-leg or left-arm-right-leg");
    load_.side = *parsed;
    load_.rate_hz = p.get_double("replay.rate_hz", 100.0, 0.0, 10000.0);
    min_subscribers_ = static_cast<int>(p.get_int("replay.min_subscribers", 0, 0, 1000));
    // -1: as many as the arm stream (a calibration session listens to both).
    min_leg_subscribers_ = static_cast<int>(p.get_int("replay.min_leg_subscribers", -1, -1, 1000));
    if (min_leg_subscribers_ < 0) min_leg_subscribers_ = min_subscribers_;
    // -1: as many as the arm stream (a self-calibration session listens to both).
    min_healthy_subscribers_ = static_cast<int>(p.get_int("replay.min_healthy_subscribers", -1, -1, 1000));
    if (min_healthy_subscribers_ < 0) min_healthy_subscribers_ = min_subscribers_;
    exit_when_done_ = p.get_bool("replay.exit_when_done", false);
    wait_timeout_s_ = p.get_double("replay.wait_timeout_s", 10.0, 0.0, 3600.0);
    udp_address_ = p.get_string("udp.bind_address", "127.0.0.1");
    udp_port_ = static_cast<std::uint16_t>(p.get_int("udp.port", 7311, 0, 65535));
    receive_buffer_bytes_ =
        static_cast<int>(p.get_int("udp.receive_buffer_bytes", 1 << 20, 0, std::int64_t{1} << 28));
    max_queued_ = static_cast<std::uint64_t>(p.get_int("udp.max_queued_datagrams", 1000, 1, 1000000));
    ranges_ = read_channel_ranges(p);
    limits_ = read_validator_limits(p);
    if (source_ == "file")
      require(!file_.empty(), "no trial to replay: give --file FILE (parameter replay.file)");
    else
      require(file_.empty(), "parameter replay.file ('" + file_ +
                                 "') is set but source.kind is udp: give one source, not both");
    require(
        !publish_healthy_ || source_ == "file",
        "parameter replay.publish_healthy: the UDP sample datagram (docs/UDP.md) carries no healthy pair; "
        "stream it from a file (source.kind file)");
  }

  ~SensorBridge() override { stop_receiver(); }

  void on_configure() override {
    Trial trial, healthy;
    std::unique_ptr<UdpSocket> socket;
    if (source_ == "file") {
      trial = io::load_trial(file_, load_);  // validated whole, or an InputError naming the field
      require(trial.size() >= 2, file_ + ": fewer than 2 samples");
      if (publish_healthy_) {
        io::LoadOptions other = load_;
        other.side = opposite(load_.side);
        healthy = io::load_trial(file_, other);
        require(healthy.size() == trial.size(),
                file_ + ": the healthy pair (replay.publish_healthy) has " + std::to_string(healthy.size()) +
                    " samples, the driving pair " + std::to_string(trial.size()));
      }
    } else {
      try {
        socket = std::make_unique<UdpSocket>(
            UdpSocket::bind(udp_address_, udp_port_, kReceiveTimeoutS, receive_buffer_bytes_));
      } catch (const InputError& e) {
        throw InputError(std::string("parameters udp.bind_address, udp.port: ") + e.what());
      }
    }
    auto validator = std::make_unique<SampleValidator>(ranges_, limits_);
    auto arm = std::make_unique<JointStateWriter>(node_.participant(), topics::kArmJointStates);
    std::unique_ptr<JointStateWriter> leg;
    if (publish_leg_) leg = std::make_unique<JointStateWriter>(node_.participant(), topics::kLegJointStates);
    std::unique_ptr<JointStateWriter> healthy_writer;
    if (publish_healthy_)
      healthy_writer = std::make_unique<JointStateWriter>(node_.participant(), topics::kHealthyJointStates);
    trial_ = std::move(trial);
    healthy_ = std::move(healthy);
    validator_ = std::move(validator);
    arm_ = std::move(arm);
    leg_ = std::move(leg);
    healthy_writer_ = std::move(healthy_writer);
    const bool right_arm = load_.side == Side::kRightArmLeftLeg;
    arm_names_ = {side_prefix(right_arm) + "shoulder_flexion", side_prefix(right_arm) + "elbow_flexion"};
    leg_names_ = {side_prefix(!right_arm) + "hip_flexion", side_prefix(!right_arm) + "knee_flexion"};
    healthy_names_ = healthy_joint_names(load_.side);
    next_ = 0;
    loops_ = 0;
    seq_ = 0;
    has_origin_ = false;
    logged_.clear();
    if (socket) {
      socket_ = std::move(socket);
      bound_port_ = socket_->local_port();
      granted_buffer_bytes_ = socket_->receive_buffer_bytes();
      std::cerr << "rehab-sensor-bridge: receiving UDP sample datagrams on " << socket_->describe()
                << " (receive buffer " << granted_buffer_bytes_ << " bytes)\n";
      if (granted_buffer_bytes_ < receive_buffer_bytes_)
        std::cerr << "rehab-sensor-bridge: warning: asked for a " << receive_buffer_bytes_
                  << "-byte receive buffer (udp.receive_buffer_bytes), got " << granted_buffer_bytes_
                  << " (raise net.core.rmem_max): a burst may be lost in the kernel\n";
      start_receiver();
    } else {
      std::cerr << "rehab-sensor-bridge: " << file_ << ": " << trial_.size() << " samples at "
                << trial_.rate_hz << " Hz (" << trial_.duration_s() << " s), x" << speed_
                << (loop_ ? ", loop" : "") << "\n";
    }
  }

  void on_activate() override {
    started_ = false;
    activated_at_ = Clock::now();
  }

  void on_cleanup() override {
    stop_receiver();
    socket_.reset();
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

  Clock::time_point on_tick(Clock::time_point now) override {
    if (source_ == "udp") return Clock::time_point::max();  // datagrams are published as they arrive
    if (!started_) {
      // Wait for the expected subscribers so that nothing is replayed into the void; with the leg stream,
      // on both streams: a calibration session or a recorder must not miss the first leg samples.
      const bool matched = arm_->matched() >= min_subscribers_ &&
                           (!leg_ || leg_->matched() >= min_leg_subscribers_) &&
                           (!healthy_writer_ || healthy_writer_->matched() >= min_healthy_subscribers_);
      const bool timed_out =
          wait_timeout_s_ > 0.0 && now - activated_at_ > std::chrono::duration<double>(wait_timeout_s_);
      if (!matched && !timed_out) return now + std::chrono::milliseconds(10);
      if (!matched) waited_out_ = true;
      started_ = true;
      anchor_wall_ = now;
      anchor_t_ = sample_time(next_);
    }
    while (next_ < trial_.size() || loop_) {
      if (next_ >= trial_.size()) {
        next_ = 0;
        ++loops_;
      }
      const double t = sample_time(next_);
      const auto due = anchor_wall_ + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>((t - anchor_t_) / speed_));
      if (due > now) return due;
      offer(trial_sample(next_, t));
      ++next_;
    }
    // The replay's end is the stream's normal end: downstream holds instead of stopping on the silence.
    end_stream();
    // Shutdown takes the cleanup path, which waits for every subscriber to acknowledge the last samples.
    if (!done_ && exit_when_done_) node_.request(Transition::kShutdown, "replay finished");
    done_ = true;
    return Clock::time_point::max();
  }

  void on_deactivate() override {
    // File: resume from the next sample on re-activation, re-anchored to the wall clock then. UDP: datagrams
    // that arrive while inactive are dropped (counted). Either way the stream ends here, normally.
    end_stream();
    started_ = false;
  }

  void diagnose(Diagnosis& d) override {
    d.add("source", source_);
    if (source_ == "file") {
      d.add("file", file_);
      d.add("samples_in_trial", static_cast<std::uint64_t>(trial_.size()));
      d.add("loops_completed", static_cast<std::uint64_t>(loops_));
    } else {
      d.add("udp_address", socket_ ? socket_->describe() : udp_address_ + ":" + std::to_string(udp_port_));
      d.add("udp_port", static_cast<std::uint64_t>(socket_ ? bound_port_ : udp_port_));
      d.add("datagrams_received", datagrams_received_);
      d.add("datagrams_while_inactive", datagrams_inactive_);
      d.add("end_datagrams", end_datagrams_);
      d.add("datagrams_dropped_queue_full", dropped_queue_full_.load());
      d.add("udp_receive_buffer_bytes", static_cast<std::uint64_t>(std::max(granted_buffer_bytes_, 0)));
      const std::uint64_t errors = receive_errors_.load();
      d.add("receive_errors", errors);
      if (dropped_queue_full_ > 0)
        d.raise(1, "datagrams dropped: more than udp.max_queued_datagrams waiting to be handled");
      if (granted_buffer_bytes_ < receive_buffer_bytes_)
        d.raise(1, "the kernel granted less receive buffer than udp.receive_buffer_bytes");
      if (errors > 0) {
        std::lock_guard<std::mutex> lock(receive_error_mutex_);
        d.raise(2, "UDP receive failed (retrying): " + receive_error_);
      }
    }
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
    if (waited_out_) d.raise(1, "started before replay.min_subscribers subscribers were matched");
    if (done_) d.raise(0, "replay finished");
  }

 private:
  // Trial time, shifted by one trial length plus one period per completed loop so that stamps keep rising.
  double sample_time(std::size_t i) const {
    const double period = trial_.duration_s() + 1.0 / trial_.rate_hz;
    return trial_.time_s[i] + static_cast<double>(loops_) * period;
  }

  SourceSample trial_sample(std::size_t i, double t) const {
    SourceSample s;
    s.seq = static_cast<std::uint64_t>(loops_) * trial_.size() + i;
    // As to_stamp rounds: the stamp of a file sample is the one it always had.
    s.time_ns = std::isfinite(t) && std::abs(t) < 9e9 ? std::llround(t * 1e9) : -1;
    for (std::size_t c = 0; c < kChannelCount; ++c) s.angles_deg[c] = trial_.angles_deg[c][i];
    s.has_leg = publish_leg_;
    if (publish_healthy_) {
      for (std::size_t c = 0; c < kChannelCount; ++c) s.healthy_deg[c] = healthy_.angles_deg[c][i];
      s.has_healthy = true;
    }
    return s;
  }

  // ---- UDP source: a thread blocks in receive (with a timeout, to see stop_), decodes each datagram into
  // one reusable buffer and queues the small decoded result for the node's thread, as DDS listeners do. At
  // most max_queued_ wait there: a flood is dropped (counted), not buffered without bound.
  struct Received {
    udp::Decoded<udp::SensorDatagram> decoded;
    std::size_t size = 0;
  };

  void start_receiver() {
    stop_ = false;
    UdpSocket* socket = socket_.get();
    receiver_ = std::thread([this, socket] {
      std::vector<std::uint8_t> buffer(UdpSocket::kMaxDatagramBytes);
      while (!stop_) {
        std::optional<std::size_t> n;
        try {
          n = socket->receive(buffer.data(), buffer.size());
        } catch (const std::exception& e) {
          // Not fatal: counted, raised as ERROR on diagnostics, and tried again after a pause.
          if (receive_errors_++ == 0)
            std::cerr << "rehab-sensor-bridge: error: " << e.what()
                      << "; retrying (counted on diagnostics)\n";
          {
            std::lock_guard<std::mutex> lock(receive_error_mutex_);
            receive_error_ = e.what();
          }
          std::this_thread::sleep_for(kReceiveRetryDelay);
          continue;
        }
        if (!n) continue;
        if (queued_.load() >= max_queued_) {
          ++dropped_queue_full_;
          continue;
        }
        ++queued_;
        node_.post([this, r = Received{udp::decode_sensor(buffer.data(), *n), *n}] {
          --queued_;
          on_datagram(r);
        });
      }
    });
  }

  void stop_receiver() {
    stop_ = true;
    if (receiver_.joinable()) receiver_.join();
  }

  void on_datagram(const Received& r) {
    if (!validator_ || !socket_) return;  // queued before a cleanup
    ++datagrams_received_;
    if (!node_.active()) {
      ++datagrams_inactive_;
      return;
    }
    const udp::Decoded<udp::SensorDatagram>& d = r.decoded;
    if (!d) {
      validator_->count_malformed(d.error);
      log_once(std::string("malformed datagram (") + std::string(udp::to_string(d.error)) + ", " +
               std::to_string(r.size) + " bytes)");
      return;
    }
    if (d.datagram.end_of_stream) {  // the sender's normal end: no sample, the stream closes here
      ++end_datagrams_;
      end_stream();
      return;
    }
    SourceSample s;
    s.stream_id = d.datagram.stream_id;
    s.seq = d.datagram.seq;
    s.time_ns = d.datagram.time_ns;
    s.angles_deg = {d.datagram.arm_deg[0], d.datagram.arm_deg[1], d.datagram.leg_deg[0],
                    d.datagram.leg_deg[1]};
    s.has_leg = d.datagram.has_leg;
    if (publish_leg_ && !s.has_leg) {  // the leg stream runs: a datagram without the leg is a leg gap
      s.angles_deg[2] = s.angles_deg[3] = std::numeric_limits<double>::quiet_NaN();
      s.has_leg = true;
    }
    if (!publish_leg_) s.has_leg = false;
    offer(s);
  }

  void log_once(const std::string& what) {
    if (logged_.insert(what.substr(0, what.find(','))).second)
      std::cerr << "rehab-sensor-bridge: refusing " << what << "; further ones are counted on diagnostics\n";
  }

  // ---- Both sources: the end of the stream (messages.hpp), once per stream, on every stream published, with
  // the stamp of its last sample.
  void end_stream() {
    if (!streaming_ || !arm_) return;
    streaming_ = false;
    ++ends_;
    sensor_msgs::msg::JointState end = end_of_stream_message(last_stamp_);
    (void)arm_->write(end);
    if (leg_) (void)leg_->write(end);
    if (healthy_writer_) (void)healthy_writer_->write(end);
  }

  // ---- Both sources: validate, stamp, publish.
  void offer(SourceSample s) {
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
      origin_ns_ = s.time_ns;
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
  std::string source_;
  std::string file_;
  io::LoadOptions load_;
  double speed_ = 1.0;
  bool loop_ = false;
  bool publish_leg_ = false;
  bool publish_healthy_ = false;
  int min_subscribers_ = 0;
  int min_leg_subscribers_ = 0;
  int min_healthy_subscribers_ = 0;
  bool exit_when_done_ = false;
  double wait_timeout_s_ = 10.0;
  std::string udp_address_;
  std::uint16_t udp_port_ = 7311;
  std::uint16_t bound_port_ = 0;  // the port bound (udp.port 0: the one the kernel picked)
  int receive_buffer_bytes_ = 0, granted_buffer_bytes_ = 0;
  std::uint64_t max_queued_ = 1000;
  ChannelRanges ranges_{};
  ValidatorLimits limits_;

  Trial trial_;
  Trial healthy_;  // replay.publish_healthy: the same file read with the opposite side
  std::unique_ptr<SampleValidator> validator_;
  std::unique_ptr<JointStateWriter> arm_, leg_, healthy_writer_;
  std::vector<std::string> arm_names_, leg_names_, healthy_names_;
  std::size_t next_ = 0;
  std::size_t loops_ = 0;
  std::uint64_t seq_ = 0;
  std::uint64_t bad_stamps_ = 0;
  bool has_origin_ = false;
  std::uint64_t origin_restarts_ = 0;  // the validator's source_restarts when the origin was taken
  std::int64_t origin_ns_ = 0;
  bool started_ = false;
  bool waited_out_ = false;
  bool done_ = false;
  bool streaming_ = false;  // samples published since the last end of stream
  builtin_interfaces::msg::Time last_stamp_;
  std::uint64_t ends_ = 0;
  Clock::time_point activated_at_, anchor_wall_;
  double anchor_t_ = 0.0;

  std::unique_ptr<UdpSocket> socket_;
  std::thread receiver_;
  std::atomic<bool> stop_{false};
  std::uint64_t datagrams_received_ = 0, datagrams_inactive_ = 0, end_datagrams_ = 0;
  std::atomic<std::uint64_t> queued_{0}, dropped_queue_full_{0}, receive_errors_{0};  // receive thread
  std::mutex receive_error_mutex_;
  std::string receive_error_;  // the last receive error (receive_error_mutex_)
  std::set<std::string> logged_;
};

}  // namespace
}  // namespace rehab::components

namespace rehab::components {

ComponentEntry sensor_bridge_component() {
  NodeSpec spec{
      "sensor_bridge",
      "rehab-sensor-bridge: the rig's arm (and leg) sample stream, replayed from a file or received over UDP",
      {{"--file", "replay.file", "trial to replay (.c3d .bvh .amc .csv)", false},
       {"--speed", "replay.speed", "replay speed, times real time", false},
       {"--loop", "replay.loop", "start over at the end", true},
       {"--source", "source.kind", "file (replay.file) or udp (live datagrams, docs/UDP.md)", false}}};
  return {std::move(spec), [](Node& node, Params& params) -> std::unique_ptr<Component> {
            return std::make_unique<SensorBridge>(node, params);
          }};
}

}  // namespace rehab::components
