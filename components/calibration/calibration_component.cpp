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
// Session kind (parameter session.kind):
//   population  the arm and leg streams, fitted with calibrate (healthy walkers' data: a population model);
//   self        the patient's healthy pair, rt/rehab/healthy/joint_states (a sensor bridge with
//               replay.publish_healthy), fitted mirrored with calibrate_mirrored: a model for the injured
//               side learned from the patient's own other arm and healthy leg (docs/METHOD.md §11). With
//               self.prior_file (a population model) the blend calibrate_blended. Fewer than self.min_cycles
//               cycles used fail the session. The diagnostics then carry the quality report: the held-out
//               played error within the session (cross_validate_self: leave one trial out, or cycle folds),
//               and with a prior the blend weight and each source's held-out error.
//   rehab-calibration --model self.yaml --param session.kind=self --param self.prior_file=population.yaml
#include "calibration_component.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include "rehab/calibration/blend.hpp"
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
  // Degrees: arm stream shoulder, elbow; leg stream hip, knee; healthy stream all four (Channel order).
  std::array<double, kChannelCount> deg{};
};

enum class SessionKind { kPopulation, kSelf };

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
    const std::string kind = p.get_string("session.kind", "population");
    require(kind == "population" || kind == "self",
            "parameter 'session.kind': '" + kind + "' is not population or self");
    kind_ = kind == "self" ? SessionKind::kSelf : SessionKind::kPopulation;
    min_cycles_ = static_cast<int>(p.get_int("self.min_cycles", 20, 1, 100000));
    prior_file_ = p.get_string("self.prior_file", "");
    require(prior_file_.empty() || kind_ == SessionKind::kSelf,
            "parameter self.prior_file ('" + prior_file_ +
                "') is set but session.kind is population: the blend is of a self session");
    healthy_names_ = healthy_joint_names(side_);
    const bool right_arm = side_ == Side::kRightArmLeftLeg;
    arm_names_ = {std::string(right_arm ? "right_" : "left_") + "shoulder_flexion",
                  std::string(right_arm ? "right_" : "left_") + "elbow_flexion"};
    leg_names_ = {std::string(right_arm ? "left_" : "right_") + "hip_flexion",
                  std::string(right_arm ? "left_" : "right_") + "knee_flexion"};
  }

  void on_configure() override {
    std::shared_ptr<const Model> prior;
    if (!prior_file_.empty()) {
      try {
        prior = std::make_shared<const Model>(io::load_model(prior_file_));  // names the file and field
      } catch (const InputError& e) {
        throw InputError(std::string("parameter self.prior_file: ") + e.what());
      }
      require(prior->side == side_, "parameter self.prior_file: " + prior_file_ + " is a model for " +
                                        std::string(to_string(prior->side)) + ", this rig is " +
                                        std::string(to_string(side_)) + " (parameter side)");
    }
    auto model = std::make_unique<ModelWriter>(node_.participant(), topics::kCalibrationModel);
    auto reader = [this](const TopicSpec& topic, Stream stream) {
      return std::make_unique<JointStateReader>(
          node_.participant(), topic, [this, stream](sensor_msgs::msg::JointState&& m) {
            node_.post([this, stream, m = std::move(m)] { on_sample(m, stream); });
          });
    };
    // Only the streams the session kind fits from: the others' samples would only be held and dropped.
    std::unique_ptr<JointStateReader> arm, leg, healthy;
    if (kind_ == SessionKind::kSelf) {
      healthy = reader(topics::kHealthyJointStates, Stream::kHealthy);
    } else {
      arm = reader(topics::kArmJointStates, Stream::kArm);
      leg = reader(topics::kLegJointStates, Stream::kLeg);
    }
    prior_ = std::move(prior);
    prior_sha256_ = prior_ ? io::sha256_file(prior_file_) : std::string();
    model_ = std::move(model);
    arm_ = std::move(arm);
    leg_ = std::move(leg);
    healthy_ = std::move(healthy);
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
    healthy_.reset();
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
    d.add("session_kind", std::string(kind_ == SessionKind::kSelf ? "self" : "population"));
    if (kind_ == SessionKind::kSelf) d.add("self_prior_file", prior_file_.empty() ? "none" : prior_file_);
    d.add("session", std::string(collecting_ ? "collecting" : "idle"));
    d.add("session_id", static_cast<std::uint64_t>(session_));
    d.add("arm_samples", static_cast<std::uint64_t>(arm_samples_.size()));
    // The source trials collected so far (the fit splits them the same way), so an operator sees a second
    // walk arrive while the session runs, not only after the fit.
    d.add("session_trials", session_trials_);
    d.add("leg_samples", static_cast<std::uint64_t>(leg_samples_.size()));
    d.add("healthy_samples", static_cast<std::uint64_t>(healthy_samples_.size()));
    d.add("samples_dropped", dropped_);
    d.add("ends_of_stream", ends_of_stream_);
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
    healthy_samples_.clear();
    session_trials_ = 0;
    rejected_ = 0;
    std::cerr << "rehab-calibration: session " << session_ << " started\n";
  }

  enum class Stream { kArm, kLeg, kHealthy };

  void on_sample(const sensor_msgs::msg::JointState& m, Stream stream) {
    if (!node_.active() || !collecting_) {
      ++dropped_;
      return;
    }
    if (is_end_of_stream(m)) {  // a walk's normal end: no sample (the next walk's seq starts it anew)
      ++ends_of_stream_;
      return;
    }
    const auto seq = parse_seq_frame_id(m.header().frame_id());
    const std::vector<std::string>& names = stream == Stream::kArm   ? arm_names_
                                            : stream == Stream::kLeg ? leg_names_
                                                                     : healthy_names_;
    if (m.name() != names || m.position().size() != names.size() || !seq) {
      if (rejected_++ == 0)
        std::cerr << "rehab-calibration: rejecting "
                  << (stream == Stream::kArm   ? "arm"
                      : stream == Stream::kLeg ? "leg"
                                               : "healthy-pair")
                  << " samples: wrong joint names, sizes or frame_id\n";
      return;
    }
    auto& dst = stream == Stream::kArm   ? arm_samples_
                : stream == Stream::kLeg ? leg_samples_
                                         : healthy_samples_;
    if (dst.size() >= max_samples_) {
      ++dropped_;
      return;
    }
    // The stream the trials are counted on, as pieces() splits it.
    if (stream != Stream::kLeg && (dst.empty() || *seq <= dst.back().seq)) ++session_trials_;
    Sample s{*seq, to_seconds(m.header().stamp()), {}};
    for (std::size_t c = 0; c < names.size(); ++c) s.deg[c] = wire_to_deg(m.position()[c]);
    dst.push_back(s);
  }

  // Throws unless sample i of a piece starting at `first` follows it in seq and at the session rate.
  void check_timing(const Sample& s, const Sample& first, std::size_t i, const std::string& what) const {
    require(s.seq == first.seq + i, what + ": sequence gap before seq=" + std::to_string(s.seq));
    require(std::abs((s.t - first.t) - static_cast<double>(i) / rate_hz_) < 1e-6,
            what + ": stamp of seq=" + std::to_string(s.seq) + " is off the session rate " +
                std::to_string(rate_hz_) + " Hz (parameter session.rate_hz)");
  }

  Trial empty_trial(const std::string& what, Side side, std::size_t n) const {
    Trial t;
    t.name = "dds:" + what;
    t.source_format = "dds";
    t.side = side;
    t.rate_hz = rate_hz_;
    for (auto& c : t.angles_deg) c.reserve(n);
    t.time_s.reserve(n);
    return t;
  }

  // Self session: each piece of the healthy stream is one trial of the healthy pair (the opposite side).
  std::vector<Trial> build_self_trials(std::vector<std::string>& labels) const {
    require(rejected_ == 0, std::to_string(rejected_) + " samples were rejected (names, sizes or frame_id)");
    require(healthy_samples_.size() < max_samples_, "more than session.max_samples samples");
    const auto healthy = pieces(healthy_samples_);
    require(!healthy.empty(), "no healthy-pair samples in the session (" + topics::kHealthyJointStates.name +
                                  ": is the sensor bridge's replay.publish_healthy on?)");
    std::vector<Trial> trials;
    for (std::size_t k = 0; k < healthy.size(); ++k) {
      const std::size_t n = healthy[k].second - healthy[k].first;
      const std::string what = "self session " + std::to_string(session_) + " trial " + std::to_string(k + 1);
      Trial t = empty_trial(what, opposite(side_), n);
      const Sample& first = healthy_samples_[healthy[k].first];
      for (std::size_t i = 0; i < n; ++i) {
        const Sample& h = healthy_samples_[healthy[k].first + i];
        check_timing(h, first, i, what + " (healthy pair)");
        t.time_s.push_back(h.t - first.t);
        for (std::size_t c = 0; c < kChannelCount; ++c) t.angles_deg[c].push_back(h.deg[c]);
      }
      validate(t);
      labels.push_back("seq=" + std::to_string(first.seq) + ".." + std::to_string(first.seq + n - 1));
      trials.push_back(std::move(t));
    }
    return trials;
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
    for (std::size_t k = 0; k < arm.size(); ++k) {
      const std::size_t n = arm[k].second - arm[k].first;
      const std::string what = "session " + std::to_string(session_) + " trial " + std::to_string(k + 1);
      require(n == leg[k].second - leg[k].first, what + ": " + std::to_string(n) + " arm samples but " +
                                                     std::to_string(leg[k].second - leg[k].first) +
                                                     " leg samples");
      Trial t = empty_trial(what, side_, n);
      const Sample& first = arm_samples_[arm[k].first];
      for (std::size_t i = 0; i < n; ++i) {
        const Sample& a = arm_samples_[arm[k].first + i];
        const Sample& l = leg_samples_[leg[k].first + i];
        check_timing(a, first, i, what + " (arm)");
        require(l.seq == a.seq && l.t == a.t, what + ": leg sample seq=" + std::to_string(l.seq) +
                                                  " does not match arm seq=" + std::to_string(a.seq));
        t.time_s.push_back(a.t - first.t);
        t.angle(Channel::kShoulder).push_back(a.deg[0]);
        t.angle(Channel::kElbow).push_back(a.deg[1]);
        t.angle(Channel::kHip).push_back(l.deg[0]);
        t.angle(Channel::kKnee).push_back(l.deg[1]);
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
      const bool self = kind_ == SessionKind::kSelf;
      std::vector<std::string> labels;
      std::vector<Trial> trials = self ? build_self_trials(labels) : build_trials(labels);
      const MethodParams params{};
      calibration::Result r;
      if (!self) {
        r = calibration::calibrate(trials, params);
      } else if (prior_) {
        try {
          r = calibration::calibrate_blended(trials, prior_, params, params.mode);
        } catch (const InputError& e) {
          throw InputError("self session with the prior " + prior_file_ + " (self.prior_file): " + e.what());
        }
        r.model.blend->prior_path = prior_file_;
        r.model.blend->prior_sha256 = prior_sha256_;
      } else {
        try {
          r = calibration::calibrate_mirrored(trials, params);
        } catch (const InputError& e) {
          throw InputError(std::string("self session: the healthy pair cannot be fitted: ") + e.what());
        }
      }
      Provenance& p = r.model.provenance;
      p.software_version = kSoftwareVersion;
      p.created_utc = io::utc_now_iso8601();
      p.command =
          std::string("rehab-calibration ") + (self ? "self " : "") + "session " + std::to_string(session_);
      const std::string streams = self ? topics::kHealthyJointStates.name
                                       : topics::kArmJointStates.name + ", " + topics::kLegJointStates.name;
      int used = 0, rejected = 0;
      for (std::size_t i = 0; i < trials.size(); ++i) {
        InputProvenance in;
        in.path = trials[i].name + " " + labels[i] + " (" + streams + ")";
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
      // Checked before anything is written: a refused self session leaves the previous model file alone.
      if (self)
        require(used >= min_cycles_,
                "self session: " + std::to_string(used) + " cycles used (" + std::to_string(rejected) +
                    " rejected) of the healthy pair, fewer than self.min_cycles = " +
                    std::to_string(min_cycles_) + "; walk longer (or more walks) before SESSION_STOP");
      std::vector<std::pair<std::string, std::string>> quality;
      if (self) quality = self_quality(trials, r, params);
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
      report_.insert(report_.end(), quality.begin(), quality.end());
      if (!model_->write(msg)) throw std::runtime_error("publishing the model failed");
      ++fitted_;
      std::cerr << "rehab-calibration: " << (self ? "self " : "") << "session " << session_ << ": "
                << trials.size() << " trials, " << used << " cycles used, " << rejected << " rejected; model "
                << model_file_ << " published (sha256 " << msg.sha256() << ")\n";
      for (const auto& w : r.warnings) std::cerr << "rehab-calibration: warning: " << w << "\n";
    } catch (const std::exception& e) {
      ++failed_;
      last_error_ = "session " + std::to_string(session_) + " failed, no model: " + e.what();
      std::cerr << "rehab-calibration: error: " << last_error_ << "\n";
    }
  }

  // The self session's quality report (diagnostics keys): the mirrored pair and the held-out played error
  // of the self model within the session; with a prior, the blend weight and what each source scores.
  std::vector<std::pair<std::string, std::string>> self_quality(const std::vector<Trial>& trials,
                                                                const calibration::Result& r,
                                                                const MethodParams& params) const {
    std::vector<std::pair<std::string, std::string>> q;
    auto num = [](double v) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.3f", v);
      return std::string(buf);
    };
    q.emplace_back("self_mirrored_from", std::string(to_string(opposite(side_))));
    const calibration::SelfCrossValidation cv = calibration::cross_validate_self(trials, params, params.mode);
    q.emplace_back("self_cv_folds", cv.folds + " x" + std::to_string(cv.fold_count) + " (" +
                                        std::to_string(cv.folds_unfitted) + " too small to calibrate)");
    q.emplace_back("self_cv_cycles", std::to_string(cv.cycles_scored));
    q.emplace_back("self_cv_hip_rmse_deg", num(cv.hip_concurrent_rmse_deg));
    q.emplace_back("self_cv_knee_rmse_deg", num(cv.knee_concurrent_rmse_deg));
    if (const auto& b = r.model.blend) {
      q.emplace_back("blend_prior_file", b->prior_path);
      q.emplace_back("blend_self_weight", num(b->self_weight));
      q.emplace_back("blend_prior_weight", num(1.0 - b->self_weight));
      // Held-out concurrent RMSE, mean of hip and knee, on the blend's folds: each source alone and mixed.
      q.emplace_back("blend_cv_self_deg", num(b->cv_self_deg));
      q.emplace_back("blend_cv_prior_deg", num(b->cv_prior_deg));
      q.emplace_back("blend_cv_blend_deg", num(b->cv_blend_deg));
    }
    for (const auto& w : cv.warnings) std::cerr << "rehab-calibration: warning: " << w << "\n";
    return q;
  }

  Node& node_;
  std::string model_file_;
  Side side_ = Side::kRightArmLeftLeg;
  double rate_hz_ = 100.0;
  bool session_on_activate_ = false;
  std::size_t max_samples_ = 1000000;
  std::vector<std::string> arm_names_, leg_names_, healthy_names_;
  SessionKind kind_ = SessionKind::kPopulation;
  int min_cycles_ = 20;
  std::string prior_file_, prior_sha256_;
  std::shared_ptr<const Model> prior_;

  std::unique_ptr<ModelWriter> model_;
  std::unique_ptr<JointStateReader> arm_, leg_, healthy_;

  bool collecting_ = false;
  std::size_t session_ = 0;
  std::vector<Sample> arm_samples_, leg_samples_, healthy_samples_;
  std::uint64_t session_trials_ = 0;  // source trials among arm_samples_ (self: healthy_samples_)
  std::uint64_t dropped_ = 0, rejected_ = 0, ends_of_stream_ = 0, fitted_ = 0, failed_ = 0;
  std::vector<std::pair<std::string, std::string>> report_;
  std::string last_error_;
};

}  // namespace
}  // namespace rehab::components

namespace rehab::components {

ComponentEntry calibration_component() {
  NodeSpec spec{
      "calibration",
      "rehab-calibration: calibration sessions (population: arm and leg; self: the healthy pair) in, "
      "the model out",
      {{"--model", "model.file", "model file to write at the end of a session", false}}};
  return {std::move(spec), [](Node& node, Params& params) -> std::unique_ptr<Component> {
            return std::make_unique<Calibration>(node, params);
          }};
}

}  // namespace rehab::components
