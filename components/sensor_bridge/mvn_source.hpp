// The sensor bridge's mvn source (source.kind mvn): the Xsens MVN real-time network stream (MVN Analyze /
// Animate "Network Streamer", UDP) received on mvn.bind_address:mvn.port, each datagram through the MVN
// decoder (components/mvn: reassembly across parts, malformed / out-of-order / duplicate / incomplete
// datagrams counted by reason and dropped), each whole sample of the chosen type turned into the rig's four
// angles (mvn_angles.hpp) and handed to the bridge as a sample (validated, stamped, published there).
//
//   rehab::components::MvnSource mvn(node, read_mvn_source_params(params), side, publish_leg);
//   mvn.configure(sink);   // binds: InputError naming the parameters
//   mvn.diagnose(d);                                            // mvn_dropped_<reason>, ...
//
// A sample's seq is MVN's sample counter, its time MVN's time code (ms).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "imu_source_params.hpp"
#include "rehab/components/node.hpp"
#include "rehab/components/udp_socket.hpp"
#include "rehab/mvn/mvn_decoder.hpp"
#include "sample_validator.hpp"
#include "source.hpp"

namespace rehab::components {

class MvnSource final : public SampleSource {
 public:
  MvnSource(Node& node, MvnSourceParams params, Side side, bool publish_leg);
  ~MvnSource() override;

  void configure(SourceSink& sink) override;
  void cleanup() override;
  void diagnose(Diagnosis& d) const override;

 private:
  void on_datagram(const std::vector<std::uint8_t>& bytes);

  Node& node_;
  MvnSourceParams params_;
  Side side_;
  bool publish_leg_;
  SourceSink* sink_ = nullptr;
  std::unique_ptr<UdpSocket> socket_;
  std::uint16_t bound_port_ = 0;
  int granted_buffer_bytes_ = 0;
  std::thread receiver_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> queued_{0}, dropped_queue_full_{0}, receive_errors_{0};
  mvn::MvnDecoder decoder_;
  std::uint64_t datagrams_ = 0, while_inactive_ = 0, samples_ = 0, other_type_ = 0, other_character_ = 0,
                missing_segments_ = 0, published_ = 0;
  std::shared_ptr<bool> alive_;
};

}  // namespace rehab::components
