// The IMU sensor-to-segment calibration file (`rehab imu calibrate` writes it, tools/rehab/cmd_imu.cpp):
// read by `rehab imu angles` and by the sensor bridge's imu source, the one reader of its fields.
//
//   rehab::components::ImuCalibrationFile cal = rehab::components::read_imu_calibration("out/imu_cal.yaml");
//   rehab::components::check_calibration_age(cal, "out/imu_cal.yaml", bag_start_ns, 12.0, "out/imu_bag");
//
// Every refusal is an InputError naming the file and the field: "out/imu_cal.yaml: sensors.forearm.
// lateral_in_sensor: must be a list of 3 numbers".
#pragma once

#include <cstdint>
#include <string>

#include "rehab/core/trial.hpp"
#include "rehab/imu/kinematics/imu_types.hpp"
#include "rehab/imu/kinematics/sensor_calibration.hpp"

namespace rehab::components {

inline constexpr const char* kImuCalibrationFormat = "rehab-imu-calibration";
inline constexpr int kImuCalibrationVersion = 1;

struct ImuCalibrationFile {
  imu::SegmentArray<imu::SensorAxes> axes;
  Side side = Side::kRightArmLeftLeg;
  double rate_hz = 0.0;                 // the sensors' rate in the calibration recording
  std::int64_t recording_start_ns = 0;  // its first sample, ns since the epoch
  std::string sha256;
};

ImuCalibrationFile read_imu_calibration(const std::string& path);

// A calibration applies to later recordings, up to `max_age_h` after it: `start_ns` is the first sample of
// the recording it is applied to (`what` names it in the message). InputError "PATH: stale: ...".
void check_calibration_age(const ImuCalibrationFile& cal, const std::string& path, std::int64_t start_ns,
                           double max_age_h, const std::string& what);

}  // namespace rehab::components
