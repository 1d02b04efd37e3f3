#include "mvn_source.hpp"

#include <iostream>

#include "mvn_angles.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

constexpr double kReceiveTimeoutS = 0.1;  // how often the receive thread looks at its stop flag
constexpr std::uint64_t kMaxQueued = 1000;

}  // namespace

MvnSource::MvnSource(Node& node, MvnSourceParams params, Side side, bool publish_leg)
    : node_(node), params_(std::move(params)), side_(side), publish_leg_(publish_leg) {}

MvnSource::~MvnSource() { cleanup(); }

void MvnSource::configure(SourceSink& sink) {
  try {
    socket_ = std::make_unique<UdpSocket>(
        UdpSocket::bind(params_.bind_address, params_.port, kReceiveTimeoutS, params_.receive_buffer_bytes));
  } catch (const InputError& e) {
    throw InputError(std::string("parameters mvn.bind_address, mvn.port: ") + e.what());
  }
  sink_ = &sink;
  decoder_ = mvn::MvnDecoder();
  bound_port_ = socket_->local_port();
  granted_buffer_bytes_ = socket_->receive_buffer_bytes();
  alive_ = std::make_shared<bool>(true);
  std::cerr << "rehab-sensor-bridge: receiving the Xsens MVN stream on " << socket_->describe() << " ("
            << (params_.joint_angles ? "type 20 joint angles" : "type 02 segment quaternions")
            << ", character " << static_cast<int>(params_.character) << ")\n";
  stop_ = false;
  UdpSocket* socket = socket_.get();
  std::weak_ptr<bool> alive = alive_;
  receiver_ = std::thread([this, socket, alive] {
    std::vector<std::uint8_t> buffer(UdpSocket::kMaxDatagramBytes);
    while (!stop_) {
      std::optional<std::size_t> n;
      try {
        n = socket->receive(buffer.data(), buffer.size());
      } catch (const std::exception& e) {
        if (receive_errors_++ == 0) std::cerr << "rehab-sensor-bridge: error: " << e.what() << "; retrying\n";
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      if (!n) continue;
      if (queued_.load() >= kMaxQueued) {
        ++dropped_queue_full_;
        continue;
      }
      ++queued_;
      node_.post([this, alive,
                  bytes = std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + static_cast<long>(*n))] {
        --queued_;
        if (alive.lock() && *alive.lock()) on_datagram(bytes);
      });
    }
  });
}

void MvnSource::cleanup() {
  if (alive_) *alive_ = false;
  stop_ = true;
  if (receiver_.joinable()) receiver_.join();
  socket_.reset();
}

void MvnSource::on_datagram(const std::vector<std::uint8_t>& bytes) {
  ++datagrams_;
  if (!node_.active()) {
    ++while_inactive_;
    return;
  }
  // Every datagram goes through the decoder (it counts the bad ones by reason, never throws).
  const std::optional<mvn::MvnSample> sample = decoder_.push(bytes.data(), bytes.size());
  if (!sample) return;
  ++samples_;
  const mvn::MessageType want =
      params_.joint_angles ? mvn::MessageType::kJointAngles : mvn::MessageType::kPoseQuaternion;
  if (sample->type != want) {
    ++other_type_;
    return;
  }
  if (sample->character_id != params_.character) {
    ++other_character_;
    return;
  }
  const auto angles =
      params_.joint_angles ? mvn_joint_angles(*sample, side_) : mvn_segment_angles(*sample, side_);
  if (!angles) {
    ++missing_segments_;
    return;
  }
  SourceSample s;
  s.seq = sample->sample_counter;
  s.time_ns = static_cast<std::int64_t>(sample->time_code_ms) * 1'000'000;
  s.angles_deg = *angles;
  s.has_leg = publish_leg_;
  ++published_;
  sink_->offer(s);
}

void MvnSource::diagnose(Diagnosis& d) const {
  d.add("mvn_address",
        socket_ ? socket_->describe() : params_.bind_address + ":" + std::to_string(params_.port));
  d.add("mvn_port", static_cast<std::uint64_t>(socket_ ? bound_port_ : params_.port));
  d.add("mvn_angles", params_.joint_angles ? "joints" : "segments");
  d.add("mvn_datagrams_received", datagrams_);
  d.add("mvn_datagrams_while_inactive", while_inactive_);
  d.add("mvn_datagrams_dropped_queue_full", dropped_queue_full_.load());
  d.add("mvn_receive_errors", receive_errors_.load());
  std::uint64_t dropped = 0;
  for (std::size_t r = 0; r < mvn::kDropReasonCount; ++r) {
    const auto reason = static_cast<mvn::DropReason>(r);
    d.add("mvn_dropped_" + std::string(mvn::to_string(reason)), decoder_.drops()[r]);
    dropped += decoder_.drops()[r];
  }
  d.add("mvn_samples", samples_);
  d.add("mvn_samples_other_type", other_type_);
  d.add("mvn_samples_other_character", other_character_);
  d.add("mvn_samples_missing_segments", missing_segments_);
  d.add("mvn_samples_published", published_);
  if (dropped > 0) d.raise(1, "MVN datagrams dropped (counted by reason)");
  if (missing_segments_ > 0) d.raise(1, "MVN samples without every segment (joint) the rig reads");
  if (dropped_queue_full_ > 0) d.raise(1, "MVN datagrams dropped: more than 1000 waiting to be handled");
  if (receive_errors_ > 0) d.raise(2, "UDP receive failed (retrying)");
}

}  // namespace rehab::components
