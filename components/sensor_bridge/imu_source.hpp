// The sensor bridge's imu source (source.kind imu): wearable IMUs over DDS, one sensor_msgs/msg/Imu topic
// per body segment (a ROS 2 IMU driver's, or `rehab play` of an IMU bag), joint angles computed online by
// the same code as `rehab imu angles` (imu/kinematics/imu_angles_online.hpp), handed to the bridge as
// samples (validated, stamped and published there as the file and udp sources' are).
//
//   rehab::components::ImuSource imu(node, read_imu_source_params(params, side, publish_leg), side, leg);
//   imu.configure(sink);   // the calibration checked (InputError naming file and field), topics subscribed
//   imu.diagnose(d);
//
// Per segment the driver's orientation is used where its message gives one (orientation_covariance[0] !=
// -1, REP 145), the rig's fusion filter where not. Without replay.publish_leg only the arm's three
// segments are subscribed; the leg segments stand still in their calibrated N-pose (their angles are not
// published). The stream's first seconds must be the N-pose (docs/IMU.md): angles are published from the
// N-pose's end (the heading alignment) on; the stamps count from the first sample set.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "imu_calibration_file.hpp"
#include "imu_source_params.hpp"
#include "imu_time_aligner.hpp"
#include "rehab/components/node.hpp"
#include "rehab/imu/kinematics/imu_angles_online.hpp"
#include "sample_validator.hpp"
#include "sensor_msgs/msg/ImuPubSubTypes.h"
#include "source.hpp"

namespace rehab::components {

// The imu topics' QoS profiles (qos_profiles.xml): best effort, volatile, as a ROS 2 driver's
// SensorDataQoS publisher (a best-effort reader matches every writer).
inline constexpr const char* kImuWriterProfile = "rehab_imu_writer";
inline constexpr const char* kImuReaderProfile = "rehab_imu_reader";
// imu.reliable: for a reliable writer (rehab play's), nothing lost.
inline constexpr const char* kImuReliableReaderProfile = "rehab_imu_reliable_reader";

// The ImuSample of a message (the driver's orientation when it gives one).
imu::ImuSample imu_sample_of(const sensor_msgs::msg::Imu& m);

class ImuSource final : public SampleSource {
 public:
  ImuSource(Node& node, ImuSourceParams params, Side side, bool publish_leg);
  ~ImuSource() override;

  // Reads and checks the calibration (InputError naming the file and field: missing, bad, stale, of the
  // other side), then subscribes; the samples go to `sink` on the node's thread.
  void configure(SourceSink& sink) override;
  void cleanup() override;
  void diagnose(Diagnosis& d) const override;

 private:
  void on_message(std::size_t segment, const sensor_msgs::msg::Imu& m);

  using ImuReader = Reader<sensor_msgs::msg::Imu, sensor_msgs::msg::ImuPubSubType>;
  Node& node_;
  ImuSourceParams params_;
  Side side_;
  bool publish_leg_;
  SourceSink* sink_ = nullptr;
  std::optional<ImuCalibrationFile> calibration_;
  std::unique_ptr<ImuTimeAligner> aligner_;
  std::unique_ptr<imu::OnlineImuAngles> angles_;
  std::vector<std::unique_ptr<ImuReader>> readers_;
  std::deque<std::int64_t> stamps_;  // stamps of the sets whose angles are not out yet
  std::size_t stamps_base_ = 0;      // set index of stamps_[0]
  bool has_origin_ = false;
  std::uint64_t messages_while_inactive_ = 0, published_ = 0;
  std::vector<ImuTimeAligner::Set> sets_;  // reused
  std::vector<imu::OnlineImuAngles::Angles> out_;
  std::shared_ptr<bool> alive_;  // posted work after cleanup finds it false
};

}  // namespace rehab::components
