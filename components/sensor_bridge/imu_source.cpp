#include "imu_source.hpp"

#include <chrono>
#include <cmath>

#include "rehab/components/topics.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {

imu::ImuSample imu_sample_of(const sensor_msgs::msg::Imu& m) {
  imu::ImuSample x;
  x.gyr_rad_s = {m.angular_velocity().x(), m.angular_velocity().y(), m.angular_velocity().z()};
  x.acc_m_s2 = {m.linear_acceleration().x(), m.linear_acceleration().y(), m.linear_acceleration().z()};
  // REP 145: orientation_covariance[0] = -1 says the driver gives no orientation.
  if (m.orientation_covariance()[0] != -1.0)
    x.orientation = Eigen::Quaterniond(m.orientation().w(), m.orientation().x(), m.orientation().y(),
                                       m.orientation().z());
  return x;
}

ImuSource::ImuSource(Node& node, ImuSourceParams params, Side side, bool publish_leg)
    : node_(node), params_(std::move(params)), side_(side), publish_leg_(publish_leg) {}

ImuSource::~ImuSource() { cleanup(); }

void ImuSource::configure(SourceSink& sink) {
  const std::string& path = params_.calibration;
  ImuCalibrationFile cal = read_imu_calibration(path);
  require(cal.side == side_, path + ": side: " + std::string(to_string(cal.side)) +
                                 ", but the bridge streams " + std::string(to_string(side_)) +
                                 " (parameter replay.side): calibrate that side's sensors");
  if (params_.max_calibration_age_h > 0.0) {
    const std::int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
    check_calibration_age(cal, path, now_ns, params_.max_calibration_age_h,
                          "now (parameter imu.max_calibration_age_h)");
  }
  auto aligner = std::make_unique<ImuTimeAligner>(params_.segments, params_.aligner);
  auto angles = std::make_unique<imu::OnlineImuAngles>(cal.axes, cal.rate_hz);
  sink_ = &sink;
  calibration_ = cal;
  aligner_ = std::move(aligner);
  angles_ = std::move(angles);
  stamps_.clear();
  stamps_base_ = 0;
  has_origin_ = false;
  alive_ = std::make_shared<bool>(true);
  for (std::size_t s = 0; s < params_.segments; ++s) {
    const TopicSpec spec{"rt" + params_.topics[s], kImuWriterProfile,
                         params_.reliable ? kImuReliableReaderProfile : kImuReaderProfile};
    std::weak_ptr<bool> alive = alive_;
    readers_.push_back(
        std::make_unique<ImuReader>(node_.participant(), spec, [this, s, alive](sensor_msgs::msg::Imu&& m) {
          // A DDS listener thread: the work is the node thread's, as every source's.
          node_.post([this, s, alive, m = std::move(m)] {
            if (alive.lock() && *alive.lock()) on_message(s, m);
          });
        }));
  }
  std::cerr << "rehab-sensor-bridge: IMUs on";
  for (std::size_t s = 0; s < params_.segments; ++s) std::cerr << " " << params_.topics[s];
  std::cerr << ", calibration " << path << " (" << cal.rate_hz << " Hz); angles from the N-pose's end on\n";
}

void ImuSource::cleanup() {
  if (alive_) *alive_ = false;
  readers_.clear();
}

void ImuSource::on_message(std::size_t segment, const sensor_msgs::msg::Imu& m) {
  if (!aligner_ || !angles_) return;
  if (!node_.active()) {
    ++messages_while_inactive_;
    return;
  }
  const std::int64_t stamp =
      static_cast<std::int64_t>(m.header().stamp().sec()) * 1'000'000'000 + m.header().stamp().nanosec();
  sets_.clear();
  aligner_->push(segment, stamp, imu_sample_of(m), sets_);
  for (ImuTimeAligner::Set& set : sets_) {
    if (!has_origin_) {
      has_origin_ = true;
      sink_->set_origin(set.stamp_ns);  // the stamps count from the stream's first set, N-pose included
    }
    // Without the leg, its segments stand in their calibrated N-pose: still, upright, facing +x.
    for (std::size_t s = params_.segments; s < imu::kImuSegmentCount; ++s) {
      imu::ImuSample still;
      still.orientation = calibration_->axes[s].sensor_to_segment();
      set.samples[s] = still;
    }
    stamps_.push_back(set.stamp_ns);
    out_.clear();
    angles_->push(set.samples, out_);
    for (const imu::OnlineImuAngles::Angles& a : out_) {
      const std::int64_t t = stamps_[a.sample - stamps_base_];
      if (a.sample < angles_->alignment_sample()) continue;  // the N-pose before its end: not published
      SourceSample s;
      s.seq = a.sample;
      s.time_ns = t;
      s.angles_deg = {a.deg[0], a.deg[1], a.deg[2], a.deg[3]};
      s.has_leg = publish_leg_;
      ++published_;
      sink_->offer(s);
    }
    // Stamps before the next sample to come out are not needed again (out, or dropped with a refused
    // N-pose); the N-pose's are held until it ends.
    while (stamps_base_ < angles_->next_output_sample() && !stamps_.empty()) {
      stamps_.pop_front();
      ++stamps_base_;
    }
  }
}

void ImuSource::diagnose(Diagnosis& d) const {
  d.add("imu_calibration", params_.calibration);
  if (!aligner_ || !angles_) return;
  const ImuTimeAligner::Counts& c = aligner_->counts();
  for (std::size_t s = 0; s < params_.segments; ++s) {
    const std::string seg(imu::segment_name(imu::kImuSegments[s]));
    d.add("imu_topic_" + seg, params_.topics[s]);
    d.add("imu_samples_" + seg, c.samples[s]);
    d.add("imu_out_of_order_" + seg, c.out_of_order[s]);
    d.add("imu_missing_" + seg, c.missing[s]);
    d.add("imu_lagging_" + seg, c.lagging[s]);
    d.add("imu_orientation_" + seg,
          angles_->samples_pushed() == 0 || angles_->phase() == imu::OnlineImuAngles::Phase::kNPose
              ? std::string("not yet known")
          : angles_->fused(imu::kImuSegments[s]) ? std::string("rig fusion")
                                                 : std::string("driver"));
  }
  d.add("imu_sets_complete", c.sets_complete);
  d.add("imu_sets_dropped_missing", c.sets_dropped_missing);
  d.add("imu_sets_dropped_lagging", c.sets_dropped_lagging);
  d.add("imu_messages_while_inactive", messages_while_inactive_);
  d.add("imu_phase", angles_->phase() == imu::OnlineImuAngles::Phase::kNPose ? "n_pose" : "tracking");
  d.add("imu_npose_refusals", angles_->npose_refusals());
  d.add("imu_samples_published", published_);
  if (c.sets_dropped_missing + c.sets_dropped_lagging > 0)
    d.raise(1, "IMU sample sets dropped (a segment missing or lagging: counted per segment)");
  std::uint64_t ooo = 0;
  for (std::size_t s = 0; s < params_.segments; ++s) ooo += c.out_of_order[s];
  if (ooo > 0) d.raise(1, "IMU samples whose stamp does not increase refused");
  if (angles_->npose_refusals() > 0)
    d.raise(1, "N-pose too short, searched again: " + angles_->last_refusal());
  if (angles_->phase() == imu::OnlineImuAngles::Phase::kNPose && c.sets_complete > 0)
    d.raise(0, "waiting for the N-pose to end (the first movement)");
}

}  // namespace rehab::components
