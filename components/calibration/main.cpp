// rehab-calibration: calibration sessions over DDS. Subscribes to the arm and leg sample streams
// (rt/rehab/arm/joint_states, rt/rehab/leg/joint_states: a sensor bridge with replay.publish_leg), collects
// them between SESSION_START and SESSION_STOP (rehab_msgs LifecycleCommand on rt/rehab/lifecycle/command),
// and on stop fits the model with rehab::calibration::calibrate, the same function as `rehab calibrate`:
//   - writes the model file (model.file),
//   - publishes it on rt/rehab/calibration/model (rehab_msgs/CalibrationModel: the file's YAML text,
//   latched),
//   - reports the fit (Table I residual mean / std, cycles used / rejected) on rt/diagnostics.
// Source trials: a session's samples are split wherever the sequence number starts over (a new sensor-bridge
// run: seq restarts at 0); each piece is one calibration trial. A --loop'ed replay is one continuous stream
// and so one trial. Samples are paired by seq; a sequence gap, unpaired samples, wrong joint names or stamps
// off the session rate fail the session: an ERROR on diagnostics, no model written or published.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <iostream>
#include <limits>
#include <sstream>

#include "rehab/calibration/calibrate.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab/version.hpp"
#include "rehab_msgs/msg/CalibrationModelPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using JointStateReader = Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using ModelWriter = Writer<rehab_msgs::msg::CalibrationModel, rehab_msgs::msg::CalibrationModelPubSubType>;

struct Sample {
  std::uint64_t seq = 0;
  double t = 0.0;
  double a = 0.0;  // shoulder or hip, degrees
  double b = 0.0;  // elbow or knee
};

// One stream's samples cut where seq starts over: [first, last) index ranges.
std::vector<std::pair<std::size_t, std::size_t>> pieces(const std::vector<Sample>& s) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::size_t begin = 0;
  for (std::size_t i = 1; i <= s.size(); ++i)
    if (i == s.size() || s[i].seq <= s[i - 1].seq) {
      if (i > begin) out.emplace_back(begin, i);
      begin = i;
    }
  return out;
}

std::string vec4(const Eigen::Vector4d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g, %.17g, %.17g]", v[0], v[1], v[2], v[3]);
  return buf;
}

class Calibration final : public Component {
 public:
  Calibration(Node& node, Params& p) : node_(node) {
    model_file_ = p.get_string("model.file", "");
    const std::string side = p.get_string("side", "right-arm-left-leg");
    const auto parsed = parse_side(side);
    require(parsed.has_value(),
            "parameter 'side': '" + side + "' is not right-arm-left-leg or left-arm-right-leg");
    side_ = *parsed;
    rate_hz_ = p.get_double("session.rate_hz", 100.0, 1.0, 10000.0);
    session_on_activate_ = p.get_bool("session.start_on_activate", false);
    max_samples_ = static_cast<std::size_t>(p.get_int("session.max_samples", 1000000, 100, 100000000));
    require(!model_file_.empty(), "no model file to write: give --model FILE (parameter model.file)");
    const bool right_arm = side_ == Side::kRightArmLeftLeg;
    arm_names_ = {std::string(right_arm ? "right_" : "left_") + "shoulder_flexion",
                  std::string(right_arm ? "right_" : "left_") + "elbow_flexion"};
    leg_names_ = {std::string(right_arm ? "left_" : "right_") + "hip_flexion",
                  std::string(right_arm ? "left_" : "right_") + "knee_flexion"};
  }

  void on_configure() override {
    auto model = std::make_unique<ModelWriter>(node_.participant(), topics::kCalibrationModel);
    auto arm = std::make_unique<JointStateReader>(
        node_.participant(), topics::kArmJointStates, [this](sensor_msgs::msg::JointState&& m) {
          node_.post([this, m = std::move(m)] { on_sample(m, true); });
        });
    auto leg = std::make_unique<JointStateReader>(
        node_.participant(), topics::kLegJointStates, [this](sensor_msgs::msg::JointState&& m) {
          node_.post([this, m = std::move(m)] { on_sample(m, false); });
        });
    model_ = std::move(model);
    arm_ = std::move(arm);
    leg_ = std::move(leg);
  }

  void on_activate() override {
    if (session_on_activate_) start_session();
  }

  void on_deactivate() override {
    if (collecting_) {
      collecting_ = false;
      std::cerr << "rehab-calibration: session " << session_ << " aborted by deactivation\n";
    }
  }

  void on_cleanup() override {
    arm_.reset();
    leg_.reset();
    if (model_ && model_->matched() > 0 && !model_->wait_for_acknowledgments(2.0))
      std::cerr << "rehab-calibration: warning: the model was not acknowledged before cleanup\n";
    model_.reset();
  }

  bool on_command(std::uint8_t command) override {
    if (!node_.active()) return false;
    if (command == rehab_msgs::msg::LifecycleCommand_Constants::SESSION_START) {
      start_session();
      return true;
    }
    if (command == rehab_msgs::msg::LifecycleCommand_Constants::SESSION_STOP) {
      if (!collecting_) return false;
      collecting_ = false;
      finish_session();
      return true;
    }
    return false;
  }

  void diagnose(Diagnosis& d) override {
    d.add("model_file", model_file_);
    d.add("session", std::string(collecting_ ? "collecting" : "idle"));
    d.add("session_id", static_cast<std::uint64_t>(session_));
    d.add("arm_samples", static_cast<std::uint64_t>(arm_samples_.size()));
    // The source trials collected so far (the fit splits them the same way), so an operator sees a second
    // walk arrive while the session runs, not only after the fit.
    d.add("session_trials", session_trials_);
    d.add("leg_samples", static_cast<std::uint64_t>(leg_samples_.size()));
    d.add("samples_dropped", dropped_);
    d.add("samples_rejected", rejected_);
    d.add("sessions_fitted", fitted_);
    d.add("sessions_failed", failed_);
    d.add("models_published", model_ ? model_->written() : 0);
    for (const auto& [k, v] : report_) d.add(k, v);
    const std::uint64_t failures = model_ ? model_->failures() : 0;
    d.add("write_failures", failures);
    if (failures > 0) d.raise(2, "model write failed");
    if (!last_error_.empty()) d.raise(2, last_error_);
    if (rejected_ > 0) d.raise(1, "samples rejected (names, sizes or stamps)");
  }

 private:
  void start_session() {
    ++session_;
    collecting_ = true;
    arm_samples_.clear();
    leg_samples_.clear();
    session_trials_ = 0;
    rejected_ = 0;
    std::cerr << "rehab-calibration: session " << session_ << " started\n";
  }

  void on_sample(const sensor_msgs::msg::JointState& m, bool is_arm) {
    if (!node_.active() || !collecting_) {
      ++dropped_;
      return;
    }
    const auto seq = parse_seq_frame_id(m.header().frame_id());
    if (m.name() != (is_arm ? arm_names_ : leg_names_) || m.position().size() != 2 || !seq) {
      if (rejected_++ == 0)
        std::cerr << "rehab-calibration: rejecting " << (is_arm ? "arm" : "leg")
                  << " samples: wrong joint names, sizes or frame_id\n";
      return;
    }
    auto& dst = is_arm ? arm_samples_ : leg_samples_;
    if (dst.size() >= max_samples_) {
      ++dropped_;
      return;
    }
    if (is_arm && (dst.empty() || *seq <= dst.back().seq)) ++session_trials_;  // as pieces() splits
    dst.push_back(
        {*seq, to_seconds(m.header().stamp()), wire_to_deg(m.position()[0]), wire_to_deg(m.position()[1])});
  }

  // Pairs the two streams into trials; throws InputError naming what is wrong.
  std::vector<Trial> build_trials(std::vector<std::string>& labels) const {
    require(rejected_ == 0, std::to_string(rejected_) + " samples were rejected (names, sizes or frame_id)");
    require(arm_samples_.size() < max_samples_ && leg_samples_.size() < max_samples_,
            "more than session.max_samples samples");
    const auto arm = pieces(arm_samples_);
    const auto leg = pieces(leg_samples_);
    require(!arm.empty(), "no arm samples in the session");
    require(!leg.empty(), "no leg samples in the session (is the sensor bridge's replay.publish_leg on?)");
    require(arm.size() == leg.size(), "the arm stream has " + std::to_string(arm.size()) +
                                          " source trials, the leg stream " + std::to_string(leg.size()));
    std::vector<Trial> trials;
    const double period = 1.0 / rate_hz_;
    for (std::size_t k = 0; k < arm.size(); ++k) {
      const std::size_t n = arm[k].second - arm[k].first;
      const std::string what = "session " + std::to_string(session_) + " trial " + std::to_string(k + 1);
      require(n == leg[k].second - leg[k].first, what + ": " + std::to_string(n) + " arm samples but " +
                                                     std::to_string(leg[k].second - leg[k].first) +
                                                     " leg samples");
      Trial t;
      t.name = "dds:" + what;
      t.source_format = "dds";
      t.side = side_;
      t.rate_hz = rate_hz_;
      for (auto& c : t.angles_deg) c.reserve(n);
      t.time_s.reserve(n);
      const Sample& first = arm_samples_[arm[k].first];
      for (std::size_t i = 0; i < n; ++i) {
        const Sample& a = arm_samples_[arm[k].first + i];
        const Sample& l = leg_samples_[leg[k].first + i];
        require(a.seq == first.seq + i, what + ": arm sequence gap before seq=" + std::to_string(a.seq));
        require(l.seq == a.seq && l.t == a.t, what + ": leg sample seq=" + std::to_string(l.seq) +
                                                  " does not match arm seq=" + std::to_string(a.seq));
        const double rel = a.t - first.t;
        require(std::abs(rel - static_cast<double>(i) * period) < 1e-6,
                what + ": stamp of seq=" + std::to_string(a.seq) + " is off the session rate " +
                    std::to_string(rate_hz_) + " Hz (parameter session.rate_hz)");
        t.time_s.push_back(rel);
        t.angle(Channel::kShoulder).push_back(a.a);
        t.angle(Channel::kElbow).push_back(a.b);
        t.angle(Channel::kHip).push_back(l.a);
        t.angle(Channel::kKnee).push_back(l.b);
      }
      validate(t);
      labels.push_back("seq=" + std::to_string(first.seq) + ".." + std::to_string(first.seq + n - 1));
      trials.push_back(std::move(t));
    }
    return trials;
  }

  void finish_session() {
    report_.clear();
    last_error_.clear();
    try {
      std::vector<std::string> labels;
      std::vector<Trial> trials = build_trials(labels);
      calibration::Result r = calibration::calibrate(trials, MethodParams{});
      Provenance& p = r.model.provenance;
      p.software_version = kSoftwareVersion;
      p.created_utc = io::utc_now_iso8601();
      p.command = "rehab-calibration session " + std::to_string(session_);
      int used = 0, rejected = 0;
      for (std::size_t i = 0; i < trials.size(); ++i) {
        InputProvenance in;
        in.path = trials[i].name + " " + labels[i] + " (" + topics::kArmJointStates.name + ", " +
                  topics::kLegJointStates.name + ")";
        in.format = "dds";
        std::string bytes;
        for (const auto& c : trials[i].angles_deg)
          bytes.append(reinterpret_cast<const char*>(c.data()), c.size() * sizeof(double));
        in.sha256 = io::sha256_hex(bytes);
        in.cycles_used = r.trials[i].cycles_used;
        for (int n : r.trials[i].rejected) in.cycles_rejected += n;
        used += in.cycles_used;
        rejected += in.cycles_rejected;
        p.inputs.push_back(in);
      }
      io::save_model(r.model, model_file_);  // validates; throws before anything is published
      rehab_msgs::msg::CalibrationModel msg;
      const auto stamp = to_stamp(
          std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
      if (stamp) msg.header().stamp(*stamp);
      msg.header().frame_id("session=" + std::to_string(session_));
      msg.format_version(static_cast<std::uint32_t>(Model::kFormatVersion));
      msg.created_utc(p.created_utc);
      msg.yaml(io::model_to_yaml(r.model));
      msg.sha256(io::sha256_hex(msg.yaml()));
      report_.emplace_back("fit_trials", std::to_string(trials.size()));
      report_.emplace_back("fit_samples", std::to_string(arm_samples_.size()));
      report_.emplace_back("fit_cycles_used", std::to_string(used));
      report_.emplace_back("fit_cycles_rejected", std::to_string(rejected));
      report_.emplace_back("fit_residual_mean", vec4(r.model.map.residual_mean));
      report_.emplace_back("fit_residual_std", vec4(r.model.map.residual_std));
      report_.emplace_back("fit_warnings", std::to_string(r.warnings.size()));
      report_.emplace_back("model_sha256", msg.sha256());
      if (!model_->write(msg)) throw std::runtime_error("publishing the model failed");
      ++fitted_;
      std::cerr << "rehab-calibration: session " << session_ << ": " << trials.size() << " trials, " << used
                << " cycles used, " << rejected << " rejected; model " << model_file_ << " published (sha256 "
                << msg.sha256() << ")\n";
      for (const auto& w : r.warnings) std::cerr << "rehab-calibration: warning: " << w << "\n";
    } catch (const std::exception& e) {
      ++failed_;
      last_error_ = "session " + std::to_string(session_) + " failed, no model: " + e.what();
      std::cerr << "rehab-calibration: error: " << last_error_ << "\n";
    }
  }

  Node& node_;
  std::string model_file_;
  Side side_ = Side::kRightArmLeftLeg;
  double rate_hz_ = 100.0;
  bool session_on_activate_ = false;
  std::size_t max_samples_ = 1000000;
  std::vector<std::string> arm_names_, leg_names_;

  std::unique_ptr<ModelWriter> model_;
  std::unique_ptr<JointStateReader> arm_, leg_;

  bool collecting_ = false;
  std::size_t session_ = 0;
  std::vector<Sample> arm_samples_, leg_samples_;
  std::uint64_t session_trials_ = 0;  // source trials among arm_samples_
  std::uint64_t dropped_ = 0, rejected_ = 0, fitted_ = 0, failed_ = 0;
  std::vector<std::pair<std::string, std::string>> report_;
  std::string last_error_;
};

}  // namespace
}  // namespace rehab::components

int main(int argc, char** argv) {
  using namespace rehab::components;
  const NodeSpec spec{"calibration",
                      "rehab-calibration: calibration sessions: arm and leg samples in, the model out",
                      {{"--model", "model.file", "model file to write at the end of a session", false}}};
  return run_component<Calibration>(argc, argv, spec);
}
