// Fuzz body of the IMU bag path (docs/IMU.md): the bytes are the SQLite database of an IMU bag, read as
// `rehab imu angles` reads one after `rehab bag reindex`: every sensor_msgs/msg/Imu topic's messages through
// the CDR decoder (imu/kinematics/imu_msg_cdr), the first six topics as the six sensors, into the
// orientation filters and the joint angles (sensor_orientations, imu_joint_angles).
// Invariants: only InputError, naming the bag folder; one angle row per sample; every angle finite within
// [-180, 180] deg or NaN (never infinite); no crash, hang or sanitizer report (the fuzzer's to catch).
// The seed is a small synthetic IMU bag (write_sample_imu_bag, make_seeds.cpp).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "bag_fuzz.hpp"
#include "fuzz_bodies.hpp"
#include "rehab/bag/bag.hpp"
#include "rehab/core/error.hpp"
#include "rehab/imu/kinematics/imu_angles.hpp"
#include "rehab/imu/kinematics/imu_msg_cdr.hpp"

namespace rehab::fuzz {

namespace {

namespace fs = std::filesystem;

// Enough samples for the rest-phase window and the filters to run; few enough to stay fast.
constexpr std::size_t kMaxSamples = 400;

}  // namespace

void write_sample_imu_bag(const std::string& dir) {
  bag::BagWriter writer(dir);
  imu::SegmentArray<std::int64_t> ids;
  for (imu::ImuSegment s : imu::kImuSegments) {
    ids[imu::index(s)] = writer.add_topic(
        {imu::imu_topic(s, Side::kRightArmLeftLeg), "sensor_msgs/msg/Imu", "cdr", "", 0, 0, ""});
  }
  // 1.2 s at 50 Hz: standing, then every sensor turning about its y axis at 1 rad/s; the last sensor gives
  // its own orientation (the other path of sensor_orientations).
  for (std::int64_t k = 0; k < 60; ++k) {
    const std::int64_t t = 1'700'000'000'000'000'000 + k * 20'000'000;
    for (imu::ImuSegment s : imu::kImuSegments) {
      imu::ImuMessage m;
      m.stamp_sec = static_cast<std::int32_t>(t / 1'000'000'000);
      m.stamp_nanosec = static_cast<std::uint32_t>(t % 1'000'000'000);
      m.frame_id = std::string(imu::segment_name(s)) + "_imu";
      m.orientation_covariance[0] = s == imu::ImuSegment::kShank ? 0.0 : -1.0;
      m.angular_velocity = {0.0, k < 30 ? 0.0 : 1.0, 0.0};
      m.linear_acceleration = {0.0, 0.0, imu::kGravity};
      writer.write(ids[imu::index(s)], t, imu::encode_imu_cdr(m));
    }
  }
  writer.close();
}

std::string fuzz_imu_bag(std::string_view bytes) {
  static const fs::path root = scratch_path("imu-bag");
  const fs::path dir = root / "session";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "session_0.db3", std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) return "cannot write the fuzz input";
  }
  const std::string source = dir.string();
  try {
    bag::reindex(source);
    const bag::BagReader reader(source);
    std::map<std::int64_t, std::size_t> sensor_of;  // topic id -> sensor slot, the first six Imu topics
    for (const bag::TopicInfo& t : reader.info().topics) {
      if (t.type == "sensor_msgs/msg/Imu" && sensor_of.size() < imu::kImuSegmentCount)
        sensor_of.emplace(t.id, sensor_of.size());
    }
    imu::SegmentArray<std::vector<imu::ImuSample>> per;
    std::size_t n = 0;
    for (const bag::Message& m : reader.messages()) {
      const auto s = sensor_of.find(m.topic_id);
      if (s == sensor_of.end() || per[s->second].size() >= kMaxSamples) continue;
      const imu::ImuMessage msg = imu::decode_imu_cdr(m.data, source + ": message " + std::to_string(++n));
      imu::ImuSample x;
      x.gyr_rad_s = msg.angular_velocity;
      x.acc_m_s2 = msg.linear_acceleration;
      if (msg.has_orientation()) x.orientation = msg.orientation;
      per[s->second].push_back(x);
    }
    if (sensor_of.size() < imu::kImuSegmentCount) return "";
    std::size_t samples = kMaxSamples;
    for (const auto& p : per) samples = std::min(samples, p.size());
    if (samples < 3) return "";
    imu::ImuStream stream;
    stream.rate_hz = 100.0;
    stream.samples.resize(samples);
    for (std::size_t k = 0; k < samples; ++k) {
      for (std::size_t s = 0; s < imu::kImuSegmentCount; ++s) stream.samples[k][s] = per[s][k];
    }
    const imu::SegmentArray<imu::SensorAxes> axes{};
    const auto q = imu::sensor_orientations(stream, axes, imu::fusion_factory());
    if (q.size() != samples) return "sensor_orientations: one orientation per sample expected";
    const auto angles = imu::imu_joint_angles(q, axes, 0);
    if (angles.size() != samples) return "imu_joint_angles: one row per sample expected";
    for (const auto& row : angles) {
      for (double a : row) {
        if (std::isinf(a) || (std::isfinite(a) && std::abs(a) > 180.0 + 1e-9))
          return "an angle outside [-180, 180] deg: " + std::to_string(a);
      }
    }
  } catch (const InputError& e) {
    return message_names_source(e.what(), source);
  } catch (const std::exception& e) {
    return std::string("not an InputError: ") + e.what();
  }
  return "";
}

}  // namespace rehab::fuzz
