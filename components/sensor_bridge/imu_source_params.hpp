// The parameters of the sensor bridge's imu source (source.kind imu, components/config/
// sensor_bridge.params.yaml `imu.*`), read and checked in one place: a bad value is an InputError naming
// the parameter, before anything is subscribed.
//
//   rehab::components::ImuSourceParams p =
//       rehab::components::read_imu_source_params(params, rehab::Side::kRightArmLeftLeg, /*leg=*/false);
//   p.topics[index(rehab::imu::ImuSegment::kForearm)];   // "/rehab/imu/right_forearm/data_raw"
//
//   imu.calibration               FILE of rehab imu calibrate (required)
//   imu.max_calibration_age_h     the calibration is stale this many hours after it was recorded (0: never)
//   imu.sync_tolerance_s          a sample set's stamps may spread this much (imu_time_aligner.hpp)
//   imu.max_lag_s                 a segment this far behind the newest stamp: the set is dropped (counted)
//   imu.reliable                  false: best-effort readers (a ROS 2 driver's SensorDataQoS); true:
//                                 reliable ones (rehab play of a bag, a driver publishing reliable)
//   imu.topics.<segment>          ROS topic of each segment (thorax, upper_arm, forearm; with
//                                 replay.publish_leg pelvis, thigh, shank); "": imu::imu_topic's convention,
//                                 /rehab/imu/<side_>segment/data_raw, as rehab imu synth writes
#pragma once

#include <cstdint>
#include <string>

#include "imu_time_aligner.hpp"
#include "rehab/components/params.hpp"
#include "rehab/core/trial.hpp"
#include "rehab/imu/kinematics/imu_types.hpp"

namespace rehab::components {

struct ImuSourceParams {
  std::string calibration;
  double max_calibration_age_h = 12.0;
  AlignerLimits aligner;
  bool reliable = false;     // imu.reliable: rehab_imu_reliable_reader instead of rehab_imu_reader
  std::size_t segments = 3;  // the first 3 (arm) or all 6 (with the leg)
  imu::SegmentArray<std::string> topics;  // ROS names, [0, segments) used
};

// `in_use` false (another source.kind): every name is still read (declared), imu.calibration not required.
ImuSourceParams read_imu_source_params(Params& p, Side side, bool publish_leg, bool in_use = true);

// source.kind mvn (`mvn.*`): the Xsens MVN network stream, UDP.
//   mvn.bind_address, mvn.port   where MVN's Network Streamer sends (its default port 9763; 0: any free port)
//   mvn.receive_buffer_bytes     SO_RCVBUF asked for
//   mvn.angles                   segments (type 02 quaternions, the rig's definitions) or joints (type 20,
//                                MVN's own joint angles)
//   mvn.character                the avatar (character id) to follow
struct MvnSourceParams {
  std::string bind_address = "127.0.0.1";
  std::uint16_t port = 9763;
  int receive_buffer_bytes = 1 << 20;
  bool joint_angles = false;  // mvn.angles: joints
  std::uint8_t character = 0;
};
MvnSourceParams read_mvn_source_params(Params& p, bool in_use = true);

// "" when `name` is a usable ROS 2 topic name (absolute, [A-Za-z0-9_] tokens separated by single '/',
// no token starting with a digit), else why not.
std::string ros_topic_name_problem(const std::string& name);

}  // namespace rehab::components
