// `rehab imu synth | calibrate | angles`: IMU bags of sensor_msgs/msg/Imu topics, one per body segment
// (docs/IMU.md).
//
//   rehab imu synth data/bandai-namco-2/dataset-2_walk_normal_001.bvh -o out/imu_bag --truth out/truth.csv
//   rehab imu calibrate out/imu_bag -o out/imu_cal.yaml
//   rehab imu angles out/imu_bag --calibration out/imu_cal.yaml -o out/angles.csv
//   rehab evaluate --model out/model.yaml out/angles.csv
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "imu_calibration_file.hpp"
#include "rehab/bag/bag.hpp"
#include "rehab/core/error.hpp"
#include "rehab/imu/kinematics/from_bvh.hpp"
#include "rehab/imu/kinematics/imu_angles.hpp"
#include "rehab/imu/kinematics/imu_angles_online.hpp"
#include "rehab/imu/kinematics/imu_msg_cdr.hpp"
#include "rehab/imu/kinematics/sensor_calibration.hpp"
#include "rehab/imu/kinematics/synth.hpp"
#include "rehab/io/bvh_motion.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab/version.hpp"

namespace rehab::cli {

namespace {

constexpr const char* kCalibrationFormat = rehab::components::kImuCalibrationFormat;
constexpr int kCalibrationVersion = rehab::components::kImuCalibrationVersion;

Side side_option(const std::string& text) {
  const std::optional<Side> side = parse_side(text);
  require(side.has_value(), "--side: '" + text + "' is not right-arm-left-leg or left-arm-right-leg");
  return *side;
}

std::string storage_file(const std::string& bag_path) { return bag::BagReader(bag_path).info().db_file; }

// The six segment topics of `side` from a bag, sample by sample (the n-th message of each topic is sample
// n), with the bag's first timestamp.
struct BagStream {
  imu::ImuStream stream;
  std::int64_t start_ns = 0;
};

BagStream read_imu_bag(const std::string& path, Side side) {
  const bag::BagReader reader(path);
  imu::SegmentArray<std::int64_t> topic_id;
  for (imu::ImuSegment s : imu::kImuSegments) {
    const std::string name = imu::imu_topic(s, side);
    const auto t = std::find_if(reader.info().topics.begin(), reader.info().topics.end(),
                                [&](const bag::TopicInfo& i) { return i.name == name; });
    require(t != reader.info().topics.end(), path + ": no topic " + name + " (the " +
                                                 std::string(imu::segment_name(s)) + " IMU for --side " +
                                                 std::string(to_string(side)) + ")");
    require(t->type == "sensor_msgs/msg/Imu",
            path + ": topic " + name + " is " + t->type + ", not sensor_msgs/msg/Imu");
    topic_id[imu::index(s)] = t->id;
  }
  imu::SegmentArray<std::vector<std::pair<std::int64_t, imu::ImuSample>>> per_topic;
  for (const bag::Message& m : reader.messages()) {
    for (std::size_t s = 0; s < imu::kImuSegmentCount; ++s) {
      if (m.topic_id != topic_id[s]) continue;
      const std::string where = path + ": " + imu::imu_topic(imu::kImuSegments[s], side) + " message " +
                                std::to_string(per_topic[s].size() + 1);
      const imu::ImuMessage msg = imu::decode_imu_cdr(m.data, where);
      imu::ImuSample x;
      x.gyr_rad_s = msg.angular_velocity;
      x.acc_m_s2 = msg.linear_acceleration;
      if (msg.has_orientation()) x.orientation = msg.orientation;
      per_topic[s].emplace_back(m.timestamp_ns, x);
    }
  }
  const std::size_t n = per_topic[0].size();
  for (std::size_t s = 1; s < imu::kImuSegmentCount; ++s) {
    require(per_topic[s].size() == n, path + ": " + imu::imu_topic(imu::kImuSegments[s], side) + " has " +
                                          std::to_string(per_topic[s].size()) + " messages, " +
                                          imu::imu_topic(imu::kImuSegments[0], side) + " has " +
                                          std::to_string(n) + ": the sensors must be sampled together");
  }
  require(n >= 3, path + ": fewer than 3 IMU samples");
  const double span_s = static_cast<double>(per_topic[0].back().first - per_topic[0].front().first) * 1e-9;
  require(span_s > 0.0, path + ": the IMU messages all have the same timestamp");
  BagStream out;
  out.start_ns = per_topic[0].front().first;
  out.stream.rate_hz = static_cast<double>(n - 1) / span_s;
  out.stream.samples.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t s = 0; s < imu::kImuSegmentCount; ++s) out.stream.samples[k][s] = per_topic[s][k].second;
  }
  return out;
}

std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os << std::setprecision(12) << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

void write_calibration(const std::string& out, const imu::SensorCalibration& cal, const std::string& bag_path,
                       const BagStream& bag, Side side) {
  std::ofstream os(out);
  require(static_cast<bool>(os), out + ": cannot write");
  os << "# IMU sensor-to-segment calibration (docs/IMU.md), made by rehab imu calibrate.\n";
  os << "format: " << kCalibrationFormat << "\nversion: " << kCalibrationVersion << "\n";
  os << "provenance:\n";
  os << "  software_version: \"" << kSoftwareVersion << "\"\n";
  os << "  created_utc: \"" << io::utc_now_iso8601() << "\"\n";
  os << "  command: " << YAML::Node(invocation()) << "\n";
  os << "  recording: " << YAML::Node(bag_path) << "\n";
  os << "  recording_sha256: " << io::sha256_file(storage_file(bag_path)) << "\n";
  os << "  recording_start_ns: " << bag.start_ns << "\n";
  os << "side: " << to_string(side) << "\n";
  os << "rate_hz: " << std::setprecision(12) << cal.rate_hz << "\n";
  os << "static_pose_s: [0, " << static_cast<double>(cal.static_end) / cal.rate_hz << "]\n";
  os << "walk_start_s: " << static_cast<double>(cal.walk_start) / cal.rate_hz << "\n";
  os << "sensors:\n";
  for (imu::ImuSegment s : imu::kImuSegments) {
    const imu::SensorAxes& a = cal.sensor[imu::index(s)];
    const Eigen::Quaterniond q = a.sensor_to_segment();
    os << "  " << imu::segment_name(s) << ":\n";
    os << "    topic: " << imu::imu_topic(s, side) << "\n";
    os << "    gyro_bias_rad_s: " << vec(a.gyro_bias_rad_s) << "\n";
    os << "    proximal_in_sensor: " << vec(a.proximal) << "\n";
    os << "    lateral_in_sensor: " << vec(a.lateral) << "\n";
    os << "    sensor_to_segment_xyzw: [" << q.x() << ", " << q.y() << ", " << q.z() << ", " << q.w()
       << "]\n";
    os << "    residuals: {static_gyro_rms_dps: " << a.static_gyro_rms_dps
       << ", gravity_error_m_s2: " << a.gravity_error_m_s2 << ", axis_planarity: " << a.axis_planarity
       << ", axis_off_orthogonal_deg: " << a.axis_off_orthogonal_deg
       << ", movement_samples: " << a.movement_samples << "}\n";
  }
  require(static_cast<bool>(os), out + ": write failed");
}

}  // namespace

void add_imu_commands(CLI::App& imu) {
  {
    auto* cmd = imu.add_subcommand(
        "synth", "Synthetic IMU bag from a BVH walk: the calibration procedure, then the walk (docs/IMU.md)");
    auto input = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto truth = std::make_shared<std::string>();
    auto side = std::make_shared<std::string>("right-arm-left-leg");
    auto seed = std::make_shared<std::uint64_t>(1);
    auto start_ns = std::make_shared<std::int64_t>(-1);
    auto rate = std::make_shared<double>(100.0);
    cmd->add_option("bvh", *input, "BVH walk")->required()->check(CLI::ExistingFile);
    cmd->add_option("-o,--output", *out, "Bag folder to write (must not exist)")->required();
    cmd->add_option("--truth", *truth, "Also write the walk's own angles at the IMU rate (canonical CSV)");
    cmd->add_option("--side", *side, "right-arm-left-leg (default) or left-arm-right-leg");
    cmd->add_option("--seed", *seed, "Random seed of the mountings and sensor errors (default 1)");
    cmd->add_option("--rate", *rate, "IMU rate in Hz (default 100)");
    cmd->add_option("--start-ns", *start_ns,
                    "Timestamp of the first sample, ns since the epoch (default: now)");
    cmd->callback([=] {
      check_output_folder(*out, "-o");
      require(!std::filesystem::exists(*out), *out + ": exists; the bag is written to a new folder");
      if (!truth->empty()) check_output_file(*truth, "--truth");
      const Side s = side_option(*side);
      io::LoadOptions load;
      load.side = s;
      imu::SynthOptions o;
      o.seed = *seed;
      o.rate_hz = *rate;
      const imu::SyntheticRecording rec =
          imu::synthesize(imu::skeleton_motion(io::read_bvh_motion(*input, load)), o);
      const std::int64_t t0 = *start_ns >= 0 ? *start_ns
                                             : std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                   std::chrono::system_clock::now().time_since_epoch())
                                                   .count();
      bag::BagWriter w(*out);
      imu::SegmentArray<std::int64_t> ids;
      for (imu::ImuSegment seg : imu::kImuSegments) {
        ids[imu::index(seg)] =
            w.add_topic({imu::imu_topic(seg, s), "sensor_msgs/msg/Imu", "cdr", "", 0, 0, ""});
      }
      for (std::size_t k = 0; k < rec.stream.samples.size(); ++k) {
        const std::int64_t t =
            t0 + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / o.rate_hz));
        for (imu::ImuSegment seg : imu::kImuSegments) {
          imu::ImuMessage m;
          m.stamp_sec = static_cast<std::int32_t>(t / 1000000000);
          m.stamp_nanosec = static_cast<std::uint32_t>(t % 1000000000);
          m.frame_id = std::string(imu::segment_name(seg)) + "_imu";
          m.orientation_covariance[0] = -1.0;  // the synthetic driver gives no orientation
          m.angular_velocity = rec.stream.samples[k][imu::index(seg)].gyr_rad_s;
          m.linear_acceleration = rec.stream.samples[k][imu::index(seg)].acc_m_s2;
          w.write(ids[imu::index(seg)], t, imu::encode_imu_cdr(m));
        }
      }
      w.close();
      if (!truth->empty()) {
        Trial trial;
        trial.name = *input;
        trial.source_format = "bvh";
        trial.side = s;
        trial.rate_hz = o.rate_hz;
        for (std::size_t k = rec.walk_start; k < rec.truth_deg.size(); ++k) {
          trial.time_s.push_back(static_cast<double>(k) / o.rate_hz);
          for (std::size_t c = 0; c < kChannelCount; ++c) trial.angles_deg[c].push_back(rec.truth_deg[k][c]);
        }
        const double first = trial.time_s.front();
        for (double& t : trial.time_s) t -= first;
        trial.start_time_s = first;
        ensure_parent_dir(*truth);
        io::write_canonical_csv(
            trial, *truth,
            {{"source", *input},
             {"source_sha256", io::sha256_file(*input)},
             {"what", "the BVH walk's own angles at the synthetic IMU rate, from the walk's start"},
             {"bag_time_of_first_row_s", std::to_string(first)}});
      }
      std::cout << *out << ": " << rec.stream.samples.size() << " samples of 6 IMUs at " << o.rate_hz
                << " Hz; the walk starts at " << static_cast<double>(rec.walk_start) / o.rate_hz << " s\n";
    });
  }
  {
    auto* cmd = imu.add_subcommand("calibrate",
                                   "Sensor-to-segment calibration from an IMU bag that starts with the "
                                   "N-pose and the calibration movements (docs/IMU.md)");
    auto input = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto side = std::make_shared<std::string>("right-arm-left-leg");
    cmd->add_option("bag", *input, "IMU bag (sensor_msgs/msg/Imu topics)")->required();
    cmd->add_option("-o,--output", *out, "Calibration file (YAML)")->required();
    cmd->add_option("--side", *side, "right-arm-left-leg (default) or left-arm-right-leg");
    cmd->callback([=] {
      check_output_file(*out, "-o");
      const Side s = side_option(*side);
      const BagStream bag = read_imu_bag(*input, s);
      imu::SensorCalibration cal;
      try {
        cal = imu::calibrate_sensors(bag.stream, {});
      } catch (const InputError& e) {
        throw InputError(*input + ": " + e.what());
      }
      ensure_parent_dir(*out);
      write_calibration(*out, cal, *input, bag, s);
      std::cout << *out << ": N-pose 0.." << static_cast<double>(cal.static_end) / cal.rate_hz
                << " s, walking from " << static_cast<double>(cal.walk_start) / cal.rate_hz << " s\n";
      for (imu::ImuSegment seg : imu::kImuSegments) {
        const imu::SensorAxes& a = cal.sensor[imu::index(seg)];
        std::cout << "  " << std::left << std::setw(10) << imu::segment_name(seg) << std::fixed
                  << std::setprecision(2) << " gyro spread " << a.static_gyro_rms_dps << " deg/s, |g| error "
                  << a.gravity_error_m_s2 << " m/s^2, axis planarity " << a.axis_planarity
                  << ", off orthogonal " << a.axis_off_orthogonal_deg << " deg\n";
      }
    });
  }
  {
    auto* cmd =
        imu.add_subcommand("angles", "Joint angles (canonical CSV) from an IMU bag and its calibration");
    auto input = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto cal_path = std::make_shared<std::string>();
    auto max_age_h = std::make_shared<double>(12.0);
    cmd->add_option("bag", *input, "IMU bag (sensor_msgs/msg/Imu topics), starting with the N-pose")
        ->required();
    cmd->add_option("-o,--output", *out, "Canonical CSV to write")->required();
    cmd->add_option("--calibration", *cal_path, "Calibration file of rehab imu calibrate")->required();
    auto walk_only = std::make_shared<bool>(false);
    cmd->add_flag(
        "--walk-only", *walk_only,
        "Leave out the calibration procedure: the CSV starts where walking does (the thigh turning), "
        "its start_time_s the walk's start in the bag");
    cmd->add_option("--max-age-h", *max_age_h,
                    "A calibration recorded more than this many hours before the bag is stale (default 12)");
    cmd->callback([=] {
      check_output_file(*out, "-o");
      const rehab::components::ImuCalibrationFile cal = rehab::components::read_imu_calibration(*cal_path);
      const BagStream bag = read_imu_bag(*input, cal.side);
      rehab::components::check_calibration_age(cal, *cal_path, bag.start_ns, *max_age_h,
                                               *input + " (limit --max-age-h)");
      // The sensors' rate is the calibration's (the sensor bridge's imu source takes it from there too):
      // the bag's own must agree with it.
      require(std::abs(bag.stream.rate_hz - cal.rate_hz) <= 0.01 * cal.rate_hz,
              *input + ": recorded at " + std::to_string(bag.stream.rate_hz) + " Hz, but " + *cal_path +
                  " (rate_hz) was calibrated at " + std::to_string(cal.rate_hz) + " Hz");
      // Sample by sample, as the sensor bridge computes them live (imu_angles_online.hpp): the bag's own
      // N-pose gives the gyro biases now and where the headings are aligned.
      imu::OnlineImuAngles online(cal.axes, cal.rate_hz);
      std::vector<imu::OnlineImuAngles::Angles> emitted;
      emitted.reserve(bag.stream.samples.size());
      for (const auto& x : bag.stream.samples) {
        online.push(x, emitted);
        if (online.npose_refusals() > 0) break;
      }
      online.finish(emitted);
      if (online.npose_refusals() > 0) throw InputError(*input + ": " + online.last_refusal());
      require(online.phase() == imu::OnlineImuAngles::Phase::kTracking &&
                  emitted.size() == bag.stream.samples.size(),
              *input + ": no N-pose at the start");
      std::vector<std::array<double, 4>> angles(emitted.size());
      for (std::size_t k = 0; k < emitted.size(); ++k) angles[k] = emitted[k].deg;
      std::size_t first = 0;
      if (*walk_only) {
        first = imu::find_walk_start(bag.stream, online.axes(), online.static_end(), {});
        require(first + 2 < angles.size(),
                *input +
                    ": --walk-only: no walking after the N-pose (the thigh never turns "
                    "faster than 0.7 rad/s)");
      }
      Trial trial;
      trial.name = *input;
      trial.source_format = "imu";
      trial.side = cal.side;
      trial.rate_hz = cal.rate_hz;
      trial.start_time_s = static_cast<double>(first) / cal.rate_hz;
      for (std::size_t k = first; k < angles.size(); ++k) {
        trial.time_s.push_back(static_cast<double>(k - first) / cal.rate_hz);
        for (std::size_t c = 0; c < kChannelCount; ++c) trial.angles_deg[c].push_back(angles[k][c]);
      }
      ensure_parent_dir(*out);
      io::write_canonical_csv(
          trial, *out,
          {{"source", *input},
           {"source_sha256", io::sha256_file(storage_file(*input))},
           {"calibration", *cal_path},
           {"calibration_sha256", io::sha256_file(*cal_path)},
           {"orientation", "driver's where given, else the fusion filter (imu/, docs/IMU.md)"}});
      std::cout << *out << ": " << angles.size() << " samples at " << bag.stream.rate_hz << " Hz\n";
    });
  }
}

}  // namespace rehab::cli
