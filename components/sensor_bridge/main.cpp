// rehab-sensor-bridge: replays a recorded trial (any importer format: .c3d .bvh .amc .csv) as the rig's
// sensor stream, in real time or at --speed times real time, optionally --loop'ed.
//
// Publishes rt/rehab/arm/joint_states (driving arm: shoulder, elbow) and, with replay.publish_leg
// (calibration sessions), rt/rehab/leg/joint_states (driven leg: hip, knee): one sensor_msgs/JointState per
// sample, header.stamp = trial time, header.frame_id = "seq=<n>" (docs/TOPICS.md). Missing samples (mocap
// gaps) travel as NaN, as the offline evaluator sees them.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>

#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/load.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using JointStateWriter = Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;

std::string side_prefix(bool right) { return right ? "right_" : "left_"; }

class SensorBridge final : public Component {
 public:
  SensorBridge(Node& node, Params& p) : node_(node) {
    file_ = p.get_string("replay.file", "");
    speed_ = p.get_double("replay.speed", 1.0, 1e-3, 1000.0);
    loop_ = p.get_bool("replay.loop", false);
    publish_leg_ = p.get_bool("replay.publish_leg", false);
    const std::string side = p.get_string("replay.side", "right-arm-left-leg");
    const auto parsed = parse_side(side);
    require(parsed.has_value(),
            "parameter 'replay.side': '" + side + "' is not right-arm-left-leg or left-arm-right-leg");
    load_.side = *parsed;
    load_.rate_hz = p.get_double("replay.rate_hz", 100.0, 0.0, 10000.0);
    min_subscribers_ = static_cast<int>(p.get_int("replay.min_subscribers", 0, 0, 1000));
    wait_timeout_s_ = p.get_double("replay.wait_timeout_s", 10.0, 0.0, 3600.0);
    require(!file_.empty(), "no trial to replay: give --file FILE (parameter replay.file)");
  }

  void on_configure() override {
    Trial trial = io::load_trial(file_, load_);  // validated whole, or an InputError naming the field
    require(trial.size() >= 2, file_ + ": fewer than 2 samples");
    auto arm = std::make_unique<JointStateWriter>(node_.participant(), topics::kArmJointStates);
    std::unique_ptr<JointStateWriter> leg;
    if (publish_leg_) leg = std::make_unique<JointStateWriter>(node_.participant(), topics::kLegJointStates);
    trial_ = std::move(trial);
    arm_ = std::move(arm);
    leg_ = std::move(leg);
    const bool right_arm = trial_.side == Side::kRightArmLeftLeg;
    arm_names_ = {side_prefix(right_arm) + "shoulder_flexion", side_prefix(right_arm) + "elbow_flexion"};
    leg_names_ = {side_prefix(!right_arm) + "hip_flexion", side_prefix(!right_arm) + "knee_flexion"};
    next_ = 0;
    loops_ = 0;
    seq_ = 0;
    missing_ = 0;
    std::cerr << "rehab-sensor-bridge: " << file_ << ": " << trial_.size() << " samples at " << trial_.rate_hz
              << " Hz (" << trial_.duration_s() << " s), x" << speed_ << (loop_ ? ", loop" : "") << "\n";
  }

  void on_activate() override {
    started_ = false;
    activated_at_ = Clock::now();
  }

  void on_cleanup() override {
    if (arm_ && arm_->matched() > 0 && !arm_->wait_for_acknowledgments(2.0))
      std::cerr << "rehab-sensor-bridge: warning: not every arm sample was acknowledged before cleanup\n";
    if (leg_ && leg_->matched() > 0 && !leg_->wait_for_acknowledgments(2.0))
      std::cerr << "rehab-sensor-bridge: warning: not every leg sample was acknowledged before cleanup\n";
    arm_.reset();
    leg_.reset();
  }

  Clock::time_point on_tick(Clock::time_point now) override {
    if (!started_) {
      // Wait for the expected subscribers so that nothing is replayed into the void.
      // With the leg stream, both streams: a calibration session must not miss the first leg samples.
      const int matched = leg_ ? std::min(arm_->matched(), leg_->matched()) : arm_->matched();
      const bool timed_out =
          wait_timeout_s_ > 0.0 && now - activated_at_ > std::chrono::duration<double>(wait_timeout_s_);
      if (matched < min_subscribers_ && !timed_out) return now + std::chrono::milliseconds(10);
      if (matched < min_subscribers_) waited_out_ = true;
      started_ = true;
      anchor_wall_ = now;
      anchor_t_ = sample_time(next_);
    }
    while (next_ < trial_.size() || loop_) {
      if (next_ >= trial_.size()) {
        next_ = 0;
        ++loops_;
      }
      const double t = sample_time(next_);
      const auto due = anchor_wall_ + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>((t - anchor_t_) / speed_));
      if (due > now) return due;
      publish(next_, t);
      ++next_;
    }
    done_ = true;
    return Clock::time_point::max();
  }

  void on_deactivate() override {
    // Resume from the next sample on re-activation, re-anchored to the wall clock then.
    started_ = false;
  }

  void diagnose(Diagnosis& d) override {
    d.add("file", file_);
    d.add("samples_published", seq_);
    d.add("samples_in_trial", static_cast<std::uint64_t>(trial_.size()));
    d.add("loops_completed", static_cast<std::uint64_t>(loops_));
    d.add("missing_values", missing_);
    d.add("bad_stamps", bad_stamps_);
    d.add("arm_subscribers", std::to_string(arm_ ? arm_->matched() : 0));
    if (leg_) d.add("leg_subscribers", std::to_string(leg_->matched()));
    const std::uint64_t failures = (arm_ ? arm_->failures() : 0) + (leg_ ? leg_->failures() : 0);
    d.add("write_failures", failures);
    if (failures > 0) d.raise(2, "writes failed");
    if (bad_stamps_ > 0) d.raise(2, "samples whose time cannot be stamped were skipped");
    if (waited_out_) d.raise(1, "started before replay.min_subscribers subscribers were matched");
    if (done_) d.raise(0, "replay finished");
  }

 private:
  // Trial time, shifted by one trial length plus one period per completed loop so that stamps keep rising.
  double sample_time(std::size_t i) const {
    const double period = trial_.duration_s() + 1.0 / trial_.rate_hz;
    return trial_.time_s[i] + static_cast<double>(loops_) * period;
  }

  void publish(std::size_t i, double t) {
    const auto stamp = to_stamp(t);
    if (!stamp) {
      ++bad_stamps_;
      return;
    }
    sensor_msgs::msg::JointState msg;
    msg.header().stamp(*stamp);
    msg.header().frame_id(seq_frame_id(seq_));
    msg.name(arm_names_);
    const double sh = trial_.angle(Channel::kShoulder)[i];
    const double el = trial_.angle(Channel::kElbow)[i];
    missing_ +=
        static_cast<std::uint64_t>(!std::isfinite(sh)) + static_cast<std::uint64_t>(!std::isfinite(el));
    msg.position({sh, el});
    // A failure is counted by the writer and raised on diagnostics; the sequence number still advances so
    // that subscribers see the gap.
    (void)arm_->write(msg);
    if (leg_) {
      msg.name(leg_names_);
      msg.position({trial_.angle(Channel::kHip)[i], trial_.angle(Channel::kKnee)[i]});
      (void)leg_->write(msg);
    }
    ++seq_;
  }

  Node& node_;
  std::string file_;
  io::LoadOptions load_;
  double speed_ = 1.0;
  bool loop_ = false;
  bool publish_leg_ = false;
  int min_subscribers_ = 0;
  double wait_timeout_s_ = 10.0;

  Trial trial_;
  std::unique_ptr<JointStateWriter> arm_, leg_;
  std::vector<std::string> arm_names_, leg_names_;
  std::size_t next_ = 0;
  std::size_t loops_ = 0;
  std::uint64_t seq_ = 0;
  std::uint64_t missing_ = 0;
  std::uint64_t bad_stamps_ = 0;
  bool started_ = false;
  bool waited_out_ = false;
  bool done_ = false;
  Clock::time_point activated_at_, anchor_wall_;
  double anchor_t_ = 0.0;
};

}  // namespace
}  // namespace rehab::components

int main(int argc, char** argv) {
  using namespace rehab::components;
  const NodeSpec spec{
      "sensor_bridge",
      "rehab-sensor-bridge: replays a recorded trial as the rig's arm (and leg) sample stream",
      {{"--file", "replay.file", "trial to replay (.c3d .bvh .amc .csv)", false},
       {"--speed", "replay.speed", "replay speed, times real time", false},
       {"--loop", "replay.loop", "start over at the end", true}}};
  return run_node(argc, argv, spec, [](Node& n, Params& p) { return std::make_unique<SensorBridge>(n, p); });
}
