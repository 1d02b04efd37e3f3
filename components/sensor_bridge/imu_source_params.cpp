#include "imu_source_params.hpp"

#include <cctype>
#include <cmath>

#include "rehab/core/error.hpp"

namespace rehab::components {

std::string ros_topic_name_problem(const std::string& name) {
  if (name.empty() || name[0] != '/') return "must be absolute (start with /)";
  if (name.size() == 1) return "has no name after /";
  if (name.back() == '/') return "must not end with /";
  bool token_start = true;
  for (std::size_t i = 1; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (c == '/') {
      if (token_start) return "has an empty token (//)";
      token_start = true;
      continue;
    }
    if (!(std::isalnum(c) || c == '_'))
      return std::string("has the character '") + name[i] + "' (only A-Z a-z 0-9 _ /)";
    if (token_start && std::isdigit(c)) return "has a token starting with a digit";
    token_start = false;
  }
  return "";
}

ImuSourceParams read_imu_source_params(Params& p, Side side, bool publish_leg, bool in_use) {
  ImuSourceParams out;
  out.calibration = p.get_string("imu.calibration", "");
  require(!in_use || !out.calibration.empty(),
          "parameter 'imu.calibration': required with source.kind imu (a file of rehab imu calibrate)");
  out.max_calibration_age_h = p.get_double("imu.max_calibration_age_h", 12.0, 0.0, 1e6);
  const double tolerance_s = p.get_double("imu.sync_tolerance_s", 0.004, 0.0, 1.0);
  const double lag_s = p.get_double("imu.max_lag_s", 0.1, 1e-3, 10.0);
  require(tolerance_s < lag_s, "parameter 'imu.sync_tolerance_s': " + std::to_string(tolerance_s) +
                                   " s must be less than imu.max_lag_s (" + std::to_string(lag_s) + " s)");
  out.aligner.tolerance_ns = static_cast<std::int64_t>(std::llround(tolerance_s * 1e9));
  out.aligner.max_lag_ns = static_cast<std::int64_t>(std::llround(lag_s * 1e9));
  out.aligner.max_pending = static_cast<std::size_t>(p.get_int("imu.max_pending_samples", 1000, 1, 100000));
  out.reliable = p.get_bool("imu.reliable", false);
  out.segments = publish_leg ? imu::kImuSegmentCount : 3;
  for (std::size_t s = 0; s < imu::kImuSegmentCount; ++s) {
    const imu::ImuSegment seg = imu::kImuSegments[s];
    const std::string name = "imu.topics." + std::string(imu::segment_name(seg));
    std::string topic = p.get_string(name, "");
    if (topic.empty()) topic = imu::imu_topic(seg, side);
    const std::string problem = ros_topic_name_problem(topic);
    require(problem.empty(), "parameter '" + name + "': '" + topic + "' is not a ROS topic name: " + problem);
    out.topics[s] = topic;
  }
  for (std::size_t a = 0; a < out.segments; ++a)
    for (std::size_t b = a + 1; b < out.segments; ++b)
      require(out.topics[a] != out.topics[b],
              "parameters 'imu.topics." + std::string(imu::segment_name(imu::kImuSegments[a])) +
                  "' and 'imu.topics." + std::string(imu::segment_name(imu::kImuSegments[b])) +
                  "': both are " + out.topics[a] + ": each segment needs its own IMU");
  return out;
}

MvnSourceParams read_mvn_source_params(Params& p, bool in_use) {
  MvnSourceParams out;
  out.bind_address = p.get_string("mvn.bind_address", "127.0.0.1");
  out.port = static_cast<std::uint16_t>(p.get_int("mvn.port", 9763, 0, 65535));
  out.receive_buffer_bytes =
      static_cast<int>(p.get_int("mvn.receive_buffer_bytes", 1 << 20, 0, std::int64_t{1} << 28));
  const std::string angles = p.get_string("mvn.angles", "segments");
  require(!in_use || angles == "segments" || angles == "joints",
          "parameter 'mvn.angles': '" + angles + "' is not segments (type 02) or joints (type 20)");
  out.joint_angles = angles == "joints";
  out.character = static_cast<std::uint8_t>(p.get_int("mvn.character", 0, 0, 255));
  require(!in_use || !out.bind_address.empty(),
          "parameter 'mvn.bind_address': empty (127.0.0.1, 0.0.0.0 ...)");
  return out;
}

}  // namespace rehab::components
