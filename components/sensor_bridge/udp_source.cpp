#include "udp_source.hpp"

#include <algorithm>
#include <iostream>
#include <limits>
#include <optional>
#include <vector>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

// How long the receive thread blocks before it looks at its stop flag: bounds the shutdown delay.
constexpr double kReceiveTimeoutS = 0.1;
// After an unexpected receive error, the receive thread waits this long before it tries again.
constexpr std::chrono::milliseconds kReceiveRetryDelay{100};

}  // namespace

UdpSourceParams read_udp_source_params(Params& p) {
  UdpSourceParams o;
  o.bind_address = p.get_string("udp.bind_address", "127.0.0.1");
  o.port = static_cast<std::uint16_t>(p.get_int("udp.port", 7311, 0, 65535));
  o.receive_buffer_bytes =
      static_cast<int>(p.get_int("udp.receive_buffer_bytes", 1 << 20, 0, std::int64_t{1} << 28));
  o.max_queued = static_cast<std::uint64_t>(p.get_int("udp.max_queued_datagrams", 1000, 1, 1000000));
  return o;
}

UdpSource::UdpSource(Node& node, UdpSourceParams params, bool publish_leg)
    : node_(node), params_(std::move(params)), publish_leg_(publish_leg) {}

UdpSource::~UdpSource() { stop_receiver(); }

void UdpSource::configure(SourceSink& sink) {
  std::unique_ptr<UdpSocket> socket;
  try {
    socket = std::make_unique<UdpSocket>(
        UdpSocket::bind(params_.bind_address, params_.port, kReceiveTimeoutS, params_.receive_buffer_bytes));
  } catch (const InputError& e) {
    throw InputError(std::string("parameters udp.bind_address, udp.port: ") + e.what());
  }
  sink_ = &sink;
  socket_ = std::move(socket);
  bound_port_ = socket_->local_port();
  granted_buffer_bytes_ = socket_->receive_buffer_bytes();
  std::cerr << "rehab-sensor-bridge: receiving UDP sample datagrams on " << socket_->describe()
            << " (receive buffer " << granted_buffer_bytes_ << " bytes)\n";
  if (granted_buffer_bytes_ < params_.receive_buffer_bytes)
    std::cerr << "rehab-sensor-bridge: warning: asked for a " << params_.receive_buffer_bytes
              << "-byte receive buffer (udp.receive_buffer_bytes), got " << granted_buffer_bytes_
              << " (raise net.core.rmem_max): a burst may be lost in the kernel\n";
  start_receiver();
}

void UdpSource::cleanup() {
  stop_receiver();
  socket_.reset();
}

void UdpSource::start_receiver() {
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
          std::cerr << "rehab-sensor-bridge: error: " << e.what() << "; retrying (counted on diagnostics)\n";
        {
          std::lock_guard<std::mutex> lock(receive_error_mutex_);
          receive_error_ = e.what();
        }
        std::this_thread::sleep_for(kReceiveRetryDelay);
        continue;
      }
      if (!n) continue;
      if (queued_.load() >= params_.max_queued) {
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

void UdpSource::stop_receiver() {
  stop_ = true;
  if (receiver_.joinable()) receiver_.join();
}

void UdpSource::on_datagram(const Received& r) {
  if (!socket_ || sink_ == nullptr) return;  // queued before a cleanup
  ++datagrams_received_;
  if (!node_.active()) {
    ++datagrams_inactive_;
    return;
  }
  const udp::Decoded<udp::SensorDatagram>& d = r.decoded;
  if (!d) {
    sink_->count_malformed(d.error);
    sink_->log_once(std::string("malformed datagram (") + std::string(udp::to_string(d.error)) + ", " +
                    std::to_string(r.size) + " bytes)");
    return;
  }
  if (d.datagram.end_of_stream) {  // the sender's normal end: no sample, the stream closes here
    ++end_datagrams_;
    sink_->end_stream();
    return;
  }
  SourceSample s;
  s.stream_id = d.datagram.stream_id;
  s.seq = d.datagram.seq;
  s.time_ns = d.datagram.time_ns;
  s.angles_deg = {d.datagram.arm_deg[0], d.datagram.arm_deg[1], d.datagram.leg_deg[0], d.datagram.leg_deg[1]};
  s.has_leg = d.datagram.has_leg;
  if (publish_leg_ && !s.has_leg) {  // the leg stream runs: a datagram without the leg is a leg gap
    s.angles_deg[2] = s.angles_deg[3] = std::numeric_limits<double>::quiet_NaN();
    s.has_leg = true;
  }
  if (!publish_leg_) s.has_leg = false;
  sink_->offer(s);
}

void UdpSource::diagnose(Diagnosis& d) const {
  d.add("udp_address",
        socket_ ? socket_->describe() : params_.bind_address + ":" + std::to_string(params_.port));
  d.add("udp_port", static_cast<std::uint64_t>(socket_ ? bound_port_ : params_.port));
  d.add("datagrams_received", datagrams_received_);
  d.add("datagrams_while_inactive", datagrams_inactive_);
  d.add("end_datagrams", end_datagrams_);
  d.add("datagrams_dropped_queue_full", dropped_queue_full_.load());
  d.add("udp_receive_buffer_bytes", static_cast<std::uint64_t>(std::max(granted_buffer_bytes_, 0)));
  const std::uint64_t errors = receive_errors_.load();
  d.add("receive_errors", errors);
  if (dropped_queue_full_ > 0)
    d.raise(1, "datagrams dropped: more than udp.max_queued_datagrams waiting to be handled");
  if (granted_buffer_bytes_ < params_.receive_buffer_bytes)
    d.raise(1, "the kernel granted less receive buffer than udp.receive_buffer_bytes");
  if (errors > 0) {
    std::lock_guard<std::mutex> lock(receive_error_mutex_);
    d.raise(2, "UDP receive failed (retrying): " + receive_error_);
  }
}

}  // namespace rehab::components
