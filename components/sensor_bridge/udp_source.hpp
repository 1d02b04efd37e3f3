// The sensor bridge's udp source (source.kind udp): live samples from a motion-capture / IMU computer as
// sensor datagrams (docs/UDP.md), each valid one offered as it arrives, at the sender's rate.
//
//   rehab::components::UdpSource udp(node, read_udp_source_params(params), /*publish_leg=*/false);
//   udp.configure(sink);   // binds: InputError naming udp.bind_address, udp.port
//
// A thread blocks in receive (with a timeout, to see its stop flag), decodes each datagram into one
// reusable buffer and queues the small decoded result for the node's thread, as DDS listeners do. At most
// udp.max_queued_datagrams wait there: a flood is dropped (counted), not buffered without bound.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "rehab/components/params.hpp"
#include "rehab/components/udp_socket.hpp"
#include "source.hpp"

namespace rehab::components {

struct UdpSourceParams {
  std::string bind_address = "127.0.0.1";
  std::uint16_t port = 7311;
  int receive_buffer_bytes = 1 << 20;
  std::uint64_t max_queued = 1000;
};
UdpSourceParams read_udp_source_params(Params& p);

class UdpSource final : public SampleSource {
 public:
  UdpSource(Node& node, UdpSourceParams params, bool publish_leg);
  ~UdpSource() override;
  void configure(SourceSink& sink) override;
  void cleanup() override;
  void diagnose(Diagnosis& d) const override;

 private:
  struct Received {
    udp::Decoded<udp::SensorDatagram> decoded;
    std::size_t size = 0;
  };
  void start_receiver();
  void stop_receiver();
  void on_datagram(const Received& r);

  Node& node_;
  UdpSourceParams params_;
  bool publish_leg_;
  SourceSink* sink_ = nullptr;
  std::unique_ptr<UdpSocket> socket_;
  std::uint16_t bound_port_ = 0;  // the port bound (udp.port 0: the one the kernel picked)
  int granted_buffer_bytes_ = 0;
  std::thread receiver_;
  std::atomic<bool> stop_{false};
  std::uint64_t datagrams_received_ = 0, datagrams_inactive_ = 0, end_datagrams_ = 0;
  std::atomic<std::uint64_t> queued_{0}, dropped_queue_full_{0}, receive_errors_{0};  // receive thread
  mutable std::mutex receive_error_mutex_;
  std::string receive_error_;  // the last receive error (receive_error_mutex_)
};

}  // namespace rehab::components
