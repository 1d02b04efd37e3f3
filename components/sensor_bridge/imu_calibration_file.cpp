#include "imu_calibration_file.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

Eigen::Vector3d read_vec(const YAML::Node& n, const std::string& where) {
  require(n && n.IsSequence() && n.size() == 3, where + ": must be a list of 3 numbers");
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) {
    try {
      v[static_cast<Eigen::Index>(i)] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(where + ": element " + std::to_string(i + 1) + " is not a number");
    }
  }
  require(v.allFinite(), where + ": not finite");
  return v;
}

}  // namespace

ImuCalibrationFile read_imu_calibration(const std::string& path) {
  require(!path.empty(), "no IMU calibration file given (make one with rehab imu calibrate)");
  require(std::filesystem::exists(path),
          path + ": no such calibration file (make one with rehab imu calibrate)");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": not YAML: " + e.what());
  }
  require(root.IsMap() && root["format"] && root["format"].as<std::string>("") == kImuCalibrationFormat,
          path + ": format: not a " + std::string(kImuCalibrationFormat) + " file");
  require(root["version"] && root["version"].as<int>(-1) == kImuCalibrationVersion,
          path + ": version: must be " + std::to_string(kImuCalibrationVersion));
  ImuCalibrationFile c;
  const std::optional<Side> side = parse_side(root["side"] ? root["side"].as<std::string>("") : "");
  require(side.has_value(), path + ": side: missing or not right-arm-left-leg / left-arm-right-leg");
  c.side = *side;
  require(root["rate_hz"].IsDefined(), path + ": rate_hz: missing");
  c.rate_hz = root["rate_hz"].as<double>(0.0);
  require(std::isfinite(c.rate_hz) && c.rate_hz > 0.0 && c.rate_hz <= 10000.0,
          path + ": rate_hz: must be a number in (0, 10000]");
  const YAML::Node prov = root["provenance"];
  require(prov && prov["recording_start_ns"].IsDefined(), path + ": provenance.recording_start_ns: missing");
  try {
    c.recording_start_ns = prov["recording_start_ns"].as<std::int64_t>();
  } catch (const YAML::Exception&) {
    throw InputError(path + ": provenance.recording_start_ns: not an integer");
  }
  c.sha256 = prov["recording_sha256"] ? prov["recording_sha256"].as<std::string>("") : "";
  const YAML::Node sensors = root["sensors"];
  require(sensors && sensors.IsMap(), path + ": sensors: missing");
  for (imu::ImuSegment s : imu::kImuSegments) {
    const std::string name(imu::segment_name(s));
    const YAML::Node n = sensors[name];
    require(n && n.IsMap(), path + ": sensors." + name + ": missing");
    imu::SensorAxes& a = c.axes[imu::index(s)];
    a.gyro_bias_rad_s = read_vec(n["gyro_bias_rad_s"], path + ": sensors." + name + ".gyro_bias_rad_s");
    a.proximal = read_vec(n["proximal_in_sensor"], path + ": sensors." + name + ".proximal_in_sensor");
    a.lateral = read_vec(n["lateral_in_sensor"], path + ": sensors." + name + ".lateral_in_sensor");
    require(std::abs(a.proximal.norm() - 1.0) < 1e-6 && std::abs(a.lateral.norm() - 1.0) < 1e-6 &&
                std::abs(a.proximal.dot(a.lateral)) < 1e-6,
            path + ": sensors." + name +
                ": proximal_in_sensor and lateral_in_sensor must be orthogonal unit vectors");
  }
  return c;
}

void check_calibration_age(const ImuCalibrationFile& cal, const std::string& path, std::int64_t start_ns,
                           double max_age_h, const std::string& what) {
  const double age_h = static_cast<double>(start_ns - cal.recording_start_ns) / 3.6e12;
  require(age_h >= -1e-9, path + ": stale: provenance.recording_start_ns is " + std::to_string(-age_h) +
                              " h after " + what + " (a calibration applies to later recordings only)");
  require(age_h <= max_age_h, path + ": stale: provenance.recording_start_ns is " + std::to_string(age_h) +
                                  " h before " + what + " (limit " + std::to_string(max_age_h) +
                                  " h): the sensors may have moved; calibrate again");
}

}  // namespace rehab::components
