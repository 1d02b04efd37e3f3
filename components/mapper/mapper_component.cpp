// rehab-mapper: the online mapper/restorer. Subscribes to the arm stream, runs rehab::OnlineMapper (the same
// class `rehab evaluate` replays offline) one sample at a time, and publishes
//   rt/rehab/leg/setpoints       one sensor_msgs/JointState per arm sample, same stamp and "seq=<n>" as
//                                the arm sample; position [hip, knee] in radians, empty while there is no
//                                setpoint yet (the actuator bridge holds);
//   rt/rehab/leg/restored_cycle  one trajectory_msgs/JointTrajectory per accepted arm cycle: the restored
//                                leg cycle sampled at the model's rate, stamped with the time it starts
//                                playing, frame_id "cycle=<id>".
// The model comes from a file (model.file / --model, read on configure) and/or from the model topic
// rt/rehab/calibration/model (model.topic, latched: a mapper started after the model was published still gets
// it). A model received while a model is in use is kept pending and taken only at a cycle boundary: on the
// sample whose step closes a cycle (MapperStep::closed) the OnlineMapper is rebuilt with it, so no cycle is
// ever mapped with two models; the new mapper warms up on the next cycle (setpoints empty until it accepts
// one, as at start); it is seeded with the old mapper's last output, so its first curve blends from where the
// leg was held (docs/METHOD.md §10). With no model yet, setpoints are empty.
// An end_of_stream message on the arm stream (messages.hpp: the sensor source ended normally), and the
// mapper's own deactivation, end the setpoint stream the same way: one end_of_stream setpoint, after which
// the actuator holds without a stop; the next arm sample starts a new stream (sequence and time audited
// afresh, the OnlineMapper restarted from the value the leg was held at). Every model installed (file or
// topic) must keep the leg curves it can produce, in the mode played, within the actuator's position limits
// (parameter limits_file, rehab::leg_range): a file model that does not fails configure; a topic model that
// does not is rejected (models_rejected, diagnostics WARN), the current one kept.
#include "mapper_component.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/leg_range.hpp"
#include "rehab/core/online_mapper.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab/safety/joint_limits.hpp"
#include "rehab_msgs/msg/CalibrationModelPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace rehab::components {
namespace {

using JointStateReader = Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using JointStateWriter = Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using TrajectoryWriter =
    Writer<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>;

using ModelReader = Reader<rehab_msgs::msg::CalibrationModel, rehab_msgs::msg::CalibrationModelPubSubType>;

// A model from the topic, checked: format version, sha256 of the YAML text, and the YAML itself (validated
// by model_from_yaml). Throws InputError naming what is wrong.
std::shared_ptr<const Model> model_from_message(const rehab_msgs::msg::CalibrationModel& m) {
  const std::string src = topics::kCalibrationModel.name + " (" + m.header().frame_id() + ")";
  require(m.format_version() == static_cast<std::uint32_t>(Model::kFormatVersion),
          src + ": format_version " + std::to_string(m.format_version()) + ", expected " +
              std::to_string(Model::kFormatVersion));
  require(io::sha256_hex(m.yaml()) == m.sha256(), src + ": sha256 does not match the YAML text");
  return std::make_shared<const Model>(io::model_from_yaml(m.yaml(), src));
}

class Mapper final : public Component {
 public:
  Mapper(Node& node, Params& p) : node_(node) {
    file_ = p.get_string("model.file", "");
    use_topic_ = p.get_bool("model.topic", true);
    mode_text_ = p.get_string("mode", "model");
    require(mode_text_ == "model" || parse_mapper_mode(mode_text_).has_value(),
            "parameter 'mode': '" + mode_text_ + "' is not model or one of " + mapper_mode_names());
    limits_file_ = p.get_string("limits_file", "");
    if (limits_file_.empty()) limits_file_ = std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml";
    require(use_topic_ || !file_.empty(),
            "no model: give --model FILE (parameter model.file) or leave model.topic true");
  }

  void on_configure() override {
    limits_ = safety::load_joint_limits(limits_file_);  // checked; InputError names the file and field
    std::shared_ptr<const Model> model;
    if (!file_.empty()) {
      model = std::make_shared<const Model>(io::load_model(file_));  // validated
      check_plausible(*model, file_);
    }
    auto setpoints = std::make_unique<JointStateWriter>(node_.participant(), topics::kLegSetpoints);
    auto cycles = std::make_unique<TrajectoryWriter>(node_.participant(), topics::kRestoredCycle);
    auto arm = std::make_unique<JointStateReader>(
        node_.participant(), topics::kArmJointStates, [this](sensor_msgs::msg::JointState&& m) {
          node_.run_or_post([this, m = std::move(m)] { on_arm(m); });
        });
    setpoints_ = std::move(setpoints);
    cycles_ = std::move(cycles);
    arm_ = std::move(arm);
    if (model) install(std::move(model), file_);
    // Last: the latched model may arrive at once, and is then installed (no mapper yet) or kept pending.
    if (use_topic_)
      models_ = std::make_unique<ModelReader>(node_.participant(), topics::kCalibrationModel,
                                              [this](rehab_msgs::msg::CalibrationModel&& m) {
                                                node_.post([this, m = std::move(m)] { on_model(m); });
                                              });
  }

  void on_cleanup() override {
    models_.reset();
    arm_.reset();  // first: no new samples queued
    if (setpoints_ && setpoints_->matched() > 0 && !setpoints_->wait_for_acknowledgments(2.0))
      std::cerr << node_.log_name() << ": warning: not every setpoint was acknowledged before cleanup\n";
    setpoints_.reset();
    cycles_.reset();
    mapper_.reset();
    model_.reset();
    pending_.reset();
    model_name_.clear();
  }

  void diagnose(Diagnosis& d) override {
    d.add("model", model_name_.empty() ? std::string("none") : model_name_);
    d.add("model_pending", std::string(pending_ ? pending_name_ : "none"));
    d.add("models_received", models_received_);
    d.add("models_rejected", models_rejected_);
    d.add("model_swaps", model_swaps_);
    d.add("mode", std::string(mapper_ ? to_string(mode_) : "-"));
    d.add("arm_samples", received_);
    d.add("arm_ends_of_stream", arm_ends_);
    d.add("setpoint_ends_of_stream", ends_);
    d.add("arm_sequence_gaps", gaps_);
    d.add("arm_samples_lost", lost_);
    d.add("arm_out_of_order", out_of_order_);
    d.add("arm_samples_rejected", rejected_);
    d.add("time_resets", time_resets_);
    d.add("setpoints_valid", valid_);
    d.add("cycles_accepted", static_cast<std::uint64_t>(mapper_ ? mapper_->accepted() : 0));
    int rejected = 0;
    if (mapper_)
      for (int n : mapper_->rejected()) rejected += n;
    d.add("cycles_rejected", static_cast<std::uint64_t>(rejected));
    d.add("out_of_calibration", static_cast<std::uint64_t>(mapper_ ? mapper_->out_of_calibration() : 0));
    d.add("setpoint_subscribers", std::to_string(setpoints_ ? setpoints_->matched() : 0));
    const std::uint64_t failures =
        (setpoints_ ? setpoints_->failures() : 0) + (cycles_ ? cycles_->failures() : 0);
    d.add("write_failures", failures);
    if (failures > 0) d.raise(2, "writes failed");
    if (lost_ > 0) d.raise(1, "arm samples lost (sequence gaps)");
    if (rejected_ > 0) d.raise(1, "arm samples rejected (names, sizes or stamps)");
    if (!model_error_.empty()) d.raise(1, model_error_);
    if (!mapper_) d.raise(1, "no model yet: setpoints are empty");
  }

 private:
  MapperMode mode_for(const Model& model) const {
    return mode_text_ == "model" ? model.params.mode : *parse_mapper_mode(mode_text_);
  }

  // Throws InputError unless every leg curve `model` can produce in the mode played fits the actuator's
  // position limits.
  void check_plausible(const Model& model, const std::string& source) const {
    const auto& l = limits_;
    const std::string why = leg_range_refusal(
        model, mode_for(model), {l[safety::kHip].min_position_deg, l[safety::kHip].max_position_deg},
        {l[safety::kKnee].min_position_deg, l[safety::kKnee].max_position_deg});
    require(why.empty(),
            "model " + source + " refused: " + why + " (actuator position limits of " + limits_file_ + ")");
  }

  // Builds the mapper for `model` (at configure, or at a cycle boundary), seeded with the last output of the
  // one it replaces; resets the time audit.
  void install(std::shared_ptr<const Model> model, const std::string& name) {
    const MapperMode mode = mode_for(*model);
    auto mapper = std::make_unique<OnlineMapper>(model, mode);
    if (mapper_ && mapper_->last_output()) mapper->seed(*mapper_->last_output());
    model_ = std::move(model);
    mode_ = mode;
    mapper_ = std::move(mapper);
    model_name_ = name;
    const bool right_arm = model_->side == Side::kRightArmLeftLeg;
    arm_names_ = {std::string(right_arm ? "right_" : "left_") + "shoulder_flexion",
                  std::string(right_arm ? "right_" : "left_") + "elbow_flexion"};
    leg_names_ = {std::string(right_arm ? "left_" : "right_") + "hip_flexion",
                  std::string(right_arm ? "left_" : "right_") + "knee_flexion"};
    std::cerr << node_.log_name() << ": model " << name << " (" << to_string(model_->side) << ", "
              << model_->rate_hz << " Hz), mode " << to_string(mode_) << "\n";
  }

  void on_model(const rehab_msgs::msg::CalibrationModel& m) {
    if (!setpoints_) return;  // cleaned up meanwhile
    ++models_received_;
    try {
      auto model = model_from_message(m);
      const std::string name = "topic " + m.header().frame_id() + " sha256=" + m.sha256().substr(0, 12);
      check_plausible(*model, name);
      model_error_.clear();
      if (!mapper_) {
        install(std::move(model), name);  // nothing is being mapped: take it now
      } else {
        pending_ = std::move(model);  // taken when the current cycle closes (a newer one replaces it)
        pending_name_ = name;
        std::cerr << node_.log_name() << ": model " << name << " pending until the next cycle boundary\n";
      }
    } catch (const std::exception& e) {
      ++models_rejected_;
      model_error_ = std::string("model rejected: ") + e.what();
      std::cerr << node_.log_name() << ": " << model_error_ << "; keeping the current model\n";
    }
  }

  // A deactivation (an operator's stop, or the shutdown of an orderly exit) ends the setpoint stream
  // normally: the actuator brakes to a hold instead of taking the silence as a lost stream.
  void on_deactivate() override { end_stream(now_stamp()); }

  // The setpoint stream's end (messages.hpp), once per stream: the next arm sample starts a new one, whose
  // sequence and time are audited afresh.
  void end_stream(const builtin_interfaces::msg::Time& stamp) {
    if (!setpoints_ || !streaming_) return;
    streaming_ = false;
    ++ends_;
    sensor_msgs::msg::JointState end = end_of_stream_message(stamp);
    (void)setpoints_->write(end);
    have_seq_ = have_t_ = false;
    if (mapper_) {  // the next stream is a new walk: start over, from the value the leg was held at
      const std::optional<LegOutput> last = mapper_->last_output();
      mapper_->reset();
      if (last) mapper_->seed(*last);
    }
  }

  static builtin_interfaces::msg::Time now_stamp() {
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    return to_stamp(std::chrono::duration<double>(wall).count()).value_or(builtin_interfaces::msg::Time{});
  }

  void on_arm(const sensor_msgs::msg::JointState& m) {
    if (!node_.active() || !setpoints_) return;  // inactive: samples are dropped, as in ROS 2
    if (is_end_of_stream(m)) {                   // the arm stream ended normally: so does the setpoint stream
      ++arm_ends_;
      end_stream(m.header().stamp());
      return;
    }
    ++received_;
    streaming_ = true;
    if (!mapper_) {  // no model yet: "no setpoint", one per arm sample all the same
      sensor_msgs::msg::JointState sp;
      sp.header() = m.header();
      (void)setpoints_->write(sp);
      return;
    }
    const auto seq = parse_seq_frame_id(m.header().frame_id());
    if (m.name() != arm_names_ || m.position().size() != 2 || !seq) {
      if (rejected_++ == 0)
        std::cerr << node_.log_name() << ": rejecting arm samples: expected names [" << arm_names_[0] << ", "
                  << arm_names_[1] << "], 2 positions and frame_id seq=<n>\n";
      return;
    }
    if (have_seq_) {
      if (*seq > next_seq_) {
        ++gaps_;
        lost_ += *seq - next_seq_;
      } else if (*seq < next_seq_) {
        ++out_of_order_;
      }
    }
    have_seq_ = true;
    next_seq_ = *seq + 1;
    const double t = to_seconds(m.header().stamp());
    if (have_t_ && !(t > last_t_)) {
      // Time went back (a replay restarted): start over rather than feed the mapper a non-increasing clock,
      // from the value the leg was left at.
      const std::optional<LegOutput> last = mapper_->last_output();
      mapper_->reset();
      if (last) mapper_->seed(*last);
      ++time_resets_;
    }
    have_t_ = true;
    last_t_ = t;

    const MapperStep step = mapper_->push({t, wire_to_deg(m.position()[0]), wire_to_deg(m.position()[1])});
    sensor_msgs::msg::JointState sp;
    sp.header() = m.header();
    sp.name(leg_names_);
    if (step.setpoint.valid) {
      sp.position({deg_to_wire(step.setpoint.hip_deg), deg_to_wire(step.setpoint.knee_deg)});
      ++valid_;
    }
    (void)setpoints_->write(sp);  // failures counted by the writer, raised on diagnostics
    if (step.mapped) publish_cycle(*step.mapped);
    if (step.closed && pending_) {  // the cycle boundary: the pending model takes over from the next sample
      install(std::move(pending_), pending_name_);
      pending_.reset();
      ++model_swaps_;
      have_t_ = false;
    }
  }

  void publish_cycle(const MappedCycle& c) {
    trajectory_msgs::msg::JointTrajectory traj;
    const auto stamp = to_stamp(c.start_t);
    if (stamp) traj.header().stamp(*stamp);
    traj.header().frame_id("cycle=" + std::to_string(c.id));
    traj.joint_names(leg_names_);
    const double period = c.restored.period_s;
    const auto n = static_cast<std::size_t>(std::max(1.0, std::round(period * model_->rate_hz)));
    traj.points().reserve(n + 1);
    for (std::size_t k = 0; k <= n; ++k) {
      const double phase = static_cast<double>(k) / static_cast<double>(n);
      trajectory_msgs::msg::JointTrajectoryPoint pt;
      pt.positions({deg_to_wire(c.restored.curve.hip.evaluate(phase)),
                    deg_to_wire(c.restored.curve.knee.evaluate(phase))});
      const auto tfs = to_stamp(phase * period);
      if (tfs) {
        pt.time_from_start().sec(tfs->sec());
        pt.time_from_start().nanosec(tfs->nanosec());
      }
      traj.points().push_back(std::move(pt));
    }
    (void)cycles_->write(traj);
  }

  Node& node_;
  std::string file_, limits_file_;
  safety::JointLimitSet limits_{};
  bool use_topic_ = true;
  std::string mode_text_;
  std::string model_name_, pending_name_, model_error_;
  std::shared_ptr<const Model> pending_;
  std::unique_ptr<ModelReader> models_;
  std::uint64_t models_received_ = 0, models_rejected_ = 0, model_swaps_ = 0;
  std::shared_ptr<const Model> model_;
  MapperMode mode_ = MapperMode::kPaper;
  std::unique_ptr<OnlineMapper> mapper_;
  std::unique_ptr<JointStateWriter> setpoints_;
  std::unique_ptr<TrajectoryWriter> cycles_;
  std::unique_ptr<JointStateReader> arm_;
  std::vector<std::string> arm_names_, leg_names_;

  bool have_seq_ = false, have_t_ = false;
  bool streaming_ = false;  // setpoints written since the last end of stream
  std::uint64_t arm_ends_ = 0, ends_ = 0;
  std::uint64_t next_seq_ = 0;
  double last_t_ = 0.0;
  std::uint64_t received_ = 0, gaps_ = 0, lost_ = 0, out_of_order_ = 0, rejected_ = 0, time_resets_ = 0,
                valid_ = 0;
};

}  // namespace
}  // namespace rehab::components

namespace rehab::components {

ComponentEntry mapper_component() {
  NodeSpec spec{"mapper",
                "rehab-mapper: arm samples in, leg setpoints and restored cycles out",
                {{"--model", "model.file", "model file (rehab calibrate -o)", false},
                 {"--mode", "mode",
                  "a mapper mode (rehab evaluate --mode), or model: the model's params.mode", false}}};
  return {std::move(spec), [](Node& node, Params& params) -> std::unique_ptr<Component> {
            return std::make_unique<Mapper>(node, params);
          }};
}

}  // namespace rehab::components
