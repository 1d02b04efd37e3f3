// `rehab imu synth | calibrate | angles`: IMU bags of sensor_msgs/msg/Imu topics, one per body segment
// (docs/IMU.md).
//
//   rehab imu synth data/bandai-namco-2/dataset-2_walk_normal_001.bvh -o out/imu_bag --truth out/truth.csv
//   rehab imu calibrate out/imu_bag -o out/imu_cal.yaml
//   rehab imu angles out/imu_bag --calibration out/imu_cal.yaml -o out/angles.csv
//   rehab evaluate --model out/model.yaml out/angles.csv
//   rehab imu import-qmt data/imu/qmt/full_body_example_data.mat -o out/qmt_bag   # the real qmt recording
//   rehab imu calibrate out/qmt_bag -o out/qmt_cal.yaml --from-walk              # no procedure in it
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
#include "rehab/imu/kinematics/loop_motion.hpp"
#include "rehab/imu/kinematics/sensor_calibration.hpp"
#include "rehab/imu/kinematics/synth.hpp"
#include "rehab/io/bvh_motion.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab/io/qmt_mat.hpp"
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
  os << "walk_end_s: " << static_cast<double>(cal.walk_end) / cal.rate_hz << "\n";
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
    auto loop_to = std::make_shared<double>(0.0);
    cmd->add_option("--loop-to", *loop_to,
                    "Loop the walk to at least this many seconds (loop_motion: copies joined at the most "
                    "similar pair of frames)");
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
      imu::SkeletonMotion walk = imu::skeleton_motion(io::read_bvh_motion(*input, load));
      if (*loop_to > 0.0) walk = imu::loop_motion(walk, *loop_to).motion;
      const imu::SyntheticRecording rec = imu::synthesize(walk, o);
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
    auto from_walk = std::make_shared<bool>(false);
    auto min_walk_s = std::make_shared<double>(10.0);
    cmd->add_option("bag", *input, "IMU bag (sensor_msgs/msg/Imu topics)")->required();
    cmd->add_option("-o,--output", *out, "Calibration file (YAML)")->required();
    cmd->add_option("--side", *side, "right-arm-left-leg (default) or left-arm-right-leg");
    cmd->add_flag("--from-walk", *from_walk,
                  "A recording without the procedure: quiet standing at the start, then walking; needs the "
                  "sensors' own orientations in one world (9D sensors, e.g. rehab imu import-qmt)");
    cmd->add_option("--min-walk-s", *min_walk_s, "--from-walk: the shortest walking stretch (default 10 s)");
    auto max_gyro_rms = std::make_shared<double>(imu::CalibrationLimits{}.max_static_gyro_rms_dps);
    cmd->add_option("--max-static-gyro-rms-dps", *max_gyro_rms,
                    "The largest gyroscope spread (deg/s RMS) still counted as standing still (default 1: a "
                    "consumer MEMS IMU's noise is about 0.1)");
    cmd->callback([=] {
      check_output_file(*out, "-o");
      const Side s = side_option(*side);
      const BagStream bag = read_imu_bag(*input, s);
      imu::SensorCalibration cal;
      imu::CalibrationLimits limits;
      limits.max_static_gyro_rms_dps = *max_gyro_rms;
      try {
        if (*from_walk) {
          imu::WalkCalibrationLimits walk;
          walk.min_walk_s = *min_walk_s;
          cal = imu::calibrate_sensors_from_walk(bag.stream, limits, walk);
        } else {
          cal = imu::calibrate_sensors(bag.stream, limits);
        }
      } catch (const InputError& e) {
        throw InputError(*input + ": " + e.what());
      }
      ensure_parent_dir(*out);
      write_calibration(*out, cal, *input, bag, s);
      std::cout << *out << ": " << (*from_walk ? "standing" : "N-pose") << " 0.."
                << static_cast<double>(cal.static_end) / cal.rate_hz << " s, walking "
                << static_cast<double>(cal.walk_start) / cal.rate_hz << ".."
                << static_cast<double>(cal.walk_end) / cal.rate_hz << " s";
      std::cout << "\n";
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
    auto from_s = std::make_shared<double>(-1.0);
    cmd->add_option("--from-s", *from_s,
                    "The CSV starts this many seconds into the bag (instead of --walk-only's first step)");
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
      require(!(*walk_only && *from_s >= 0.0), "--walk-only and --from-s: give one of them");
      if (*from_s >= 0.0) {
        first = static_cast<std::size_t>(std::llround(*from_s * bag.stream.rate_hz));
        require(first + 2 < angles.size(), "--from-s " + std::to_string(*from_s) + ": beyond " + *input +
                                               "'s " + std::to_string(angles.size()) + " samples");
      }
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
  {
    auto* cmd = imu.add_subcommand(
        "import-qmt",
        "IMU bag from a MAT file in the qmt full-body layout (data/imu/qmt): the six segments of --side, "
        "each with its own orientation (docs/IMU.md)");
    auto input = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto side = std::make_shared<std::string>("right-arm-left-leg");
    auto own = std::make_shared<bool>(false);
    auto start_ns = std::make_shared<std::int64_t>(-1);
    cmd->add_option("mat", *input, "MAT file (t and per segment acc, gyr, quat)")->required();
    cmd->add_option("-o,--output", *out, "Bag folder to write (must not exist)")->required();
    cmd->add_option("--side", *side, "right-arm-left-leg (default) or left-arm-right-leg");
    // Default: no orientation (orientation_covariance[0] = -1), the rig's fusion filter computes it. The
    // example's own quaternions do not turn its accelerometers' gravity onto any axis of one world
    // (docs/IMU.md "The real qmt recording"), so they are carried only when asked for.
    cmd->add_flag("--sensor-orientation", *own,
                  "Carry the file's own quaternions as the messages' orientation (default: -1 covariance, "
                  "the rig's fusion filter)");
    cmd->add_option("--start-ns", *start_ns,
                    "Timestamp of the first sample, ns since the epoch (default: now)");
    cmd->callback([=] {
      check_output_folder(*out, "-o");
      require(!std::filesystem::exists(*out), *out + ": exists; the bag is written to a new folder");
      const Side s = side_option(*side);
      const bool right_arm = s == Side::kRightArmLeftLeg;
      // The qmt segment each of the rig's six sensors is read from.
      imu::SegmentArray<std::string> source;
      source[imu::index(imu::ImuSegment::kThorax)] = "upper_back";
      source[imu::index(imu::ImuSegment::kUpperArm)] = right_arm ? "upper_arm_right" : "upper_arm_left";
      source[imu::index(imu::ImuSegment::kForearm)] = right_arm ? "forearm_right" : "forearm_left";
      source[imu::index(imu::ImuSegment::kPelvis)] = "hip";
      source[imu::index(imu::ImuSegment::kThigh)] = right_arm ? "upper_leg_left" : "upper_leg_right";
      source[imu::index(imu::ImuSegment::kShank)] = right_arm ? "lower_leg_left" : "lower_leg_right";
      const io::QmtRecording rec = io::read_qmt_mat(*input, {source.begin(), source.end()});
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
      for (std::size_t k = 0; k < rec.time_s.size(); ++k) {
        const std::int64_t t =
            t0 + static_cast<std::int64_t>(std::llround((rec.time_s[k] - rec.time_s.front()) * 1e9));
        for (imu::ImuSegment seg : imu::kImuSegments) {
          const io::QmtSegment& q = rec.segments.at(source[imu::index(seg)]);
          imu::ImuMessage m;
          m.stamp_sec = static_cast<std::int32_t>(t / 1000000000);
          m.stamp_nanosec = static_cast<std::uint32_t>(t % 1000000000);
          m.frame_id = source[imu::index(seg)];
          m.orientation = q.orientation[k];
          m.orientation_covariance[0] = *own ? 0.0 : -1.0;  // REP 145: -1 = no orientation
          m.angular_velocity = q.gyr_rad_s[k];
          m.linear_acceleration = q.acc_m_s2[k];
          w.write(ids[imu::index(seg)], t, imu::encode_imu_cdr(m));
        }
      }
      w.close();
      std::cout << *out << ": " << rec.time_s.size() << " samples of 6 IMUs at " << rec.rate_hz << " Hz from "
                << *input << (*own ? " (the file's own orientation)" : " (no orientation: the rig's fusion)")
                << "\n";
    });
  }
  {
    auto* cmd = imu.add_subcommand(
        "drift",
        "The long-run drift of the IMU angles: a BVH walk looped to --duration, synthetic sensors after the "
        "calibration procedure, calibrated, angles as the sensor bridge computes them live "
        "(OnlineImuAngles) against the walk's own (docs/IMU.md)");
    auto input = std::make_shared<std::string>();
    auto duration = std::make_shared<double>(600.0);
    auto seed = std::make_shared<std::uint64_t>(1);
    auto window = std::make_shared<double>(60.0);
    cmd->add_option("bvh", *input, "BVH walk")->required()->check(CLI::ExistingFile);
    cmd->add_option("--duration", *duration, "Seconds of walking (default 600)");
    cmd->add_option("--seed", *seed, "Random seed of the mountings and sensor errors (default 1)");
    cmd->add_option("--window", *window, "The first and last window compared, seconds (default 60)");
    auto bias_walk = std::make_shared<double>(imu::ImuErrorModel{}.gyro_bias_walk_dps_per_rts);
    cmd->add_option("--gyro-bias-walk", *bias_walk,
                    "The gyroscopes' bias random walk, deg/s per sqrt(s) (default 0.004, BMI160-class)");
    auto no_heading = std::make_shared<bool>(false);
    cmd->add_flag("--no-heading-correction", *no_heading,
                  "Without the steady-walking heading correction (heading_drift.hpp), to compare");
    cmd->callback([=] {
      require(*window > 0.0 && *window * 2.0 <= *duration,
              "--window: must be > 0 and at most half of --duration");
      const imu::LoopedMotion looped =
          imu::loop_motion(imu::skeleton_motion(io::read_bvh_motion(*input, {})), *duration);
      imu::SynthOptions o;
      o.seed = *seed;
      o.errors.gyro_bias_walk_dps_per_rts = *bias_walk;
      const imu::SyntheticRecording rec = imu::synthesize(looped.motion, o);
      imu::SensorCalibration cal;
      try {
        cal = imu::calibrate_sensors(rec.stream, {});
      } catch (const InputError& e) {
        throw InputError(*input + ": " + e.what());
      }
      imu::OnlineAnglesOptions online_options;
      online_options.heading.enabled = !*no_heading;
      imu::OnlineImuAngles online(cal.sensor, o.rate_hz, imu::fusion_factory(), online_options);
      std::vector<imu::OnlineImuAngles::Angles> emitted;
      for (const auto& x : rec.stream.samples) online.push(x, emitted);
      online.finish(emitted);
      require(online.phase() == imu::OnlineImuAngles::Phase::kTracking,
              *input + ": the synthetic recording's N-pose was not found");
      std::vector<std::array<double, 4>> angles(rec.stream.samples.size());
      for (auto& a : angles) a.fill(NAN);
      for (const auto& a : emitted) angles.at(a.sample) = a.deg;
      const std::size_t begin = rec.walk_start;
      const std::size_t end = angles.size();
      const auto w = static_cast<std::size_t>(*window * o.rate_hz);
      struct Stats {
        double sum = 0.0, sq = 0.0;
        std::size_t n = 0;
        void add(double e) {
          if (!std::isfinite(e)) return;
          sum += e;
          sq += e * e;
          ++n;
        }
        double mean() const { return n ? sum / static_cast<double>(n) : NAN; }
        double rmse() const { return n ? std::sqrt(sq / static_cast<double>(n)) : NAN; }
      };
      std::cout << *input << ": " << std::fixed << std::setprecision(1)
                << static_cast<double>(end - begin) / o.rate_hz << " s of walking (the walk's frames "
                << looped.seam_begin << ".." << looped.seam_end << " looped " << looped.copies
                << " times, seam mismatch " << std::setprecision(2) << looped.seam_mismatch_deg
                << " deg), seed " << *seed << "\n";
      std::cout << "joint     RMSE all   first " << std::setprecision(0) << *window
                << " s: mean  RMSE   last " << *window << " s: mean  RMSE   mean change\n";
      for (std::size_t c = 0; c < kChannelCount; ++c) {
        Stats all, first, last;
        for (std::size_t k = begin; k < end; ++k) {
          const double e = angles[k][c] - rec.truth_deg[k][c];
          all.add(e);
          if (k < begin + w) first.add(e);
          if (k + w >= end) last.add(e);
        }
        std::cout << std::left << std::setw(9) << kChannelNames[c] << std::right << std::setprecision(2)
                  << std::setw(9) << all.rmse() << std::setw(19) << first.mean() << std::setw(7)
                  << first.rmse() << std::setw(18) << last.mean() << std::setw(7) << last.rmse()
                  << std::setw(14) << last.mean() - first.mean() << "\n";
      }
    });
  }
}

}  // namespace rehab::cli
