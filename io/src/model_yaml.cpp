#include "rehab/io/model_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>

#include "rehab/core/error.hpp"
#include "rehab/core/phase_estimator.hpp"

namespace rehab::io {

namespace {

constexpr const char* kFormatName = "rehab-rig model";

// Shortest decimal that parses back to exactly `v` (15, 16 or 17 significant digits).
std::string num(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\x%02x", static_cast<unsigned char>(c));
      out += esc;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

template <typename Vec>
std::string list(const Vec& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(v.size()); ++i) out += (i ? ", " : "") + num(v[i]);
  return out + "]";
}

std::string int_list(const std::vector<int>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + std::to_string(v[i]);
  return out + "]";
}

void matrix(std::ostringstream& os, const std::string& indent, const Eigen::MatrixXd& m) {
  if (m.rows() == 0) {
    os << " []\n";
    return;
  }
  os << "\n";
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    os << indent << "- " << list(Eigen::VectorXd(m.row(r).transpose())) << "\n";
}

std::string curve(const LegCurve& c) {
  return "{hip: " + list(c.hip.coefficients()) + ", knee: " + list(c.knee.coefficients()) + "}";
}

template <typename T>
std::string param_text(const T& v) {
  if constexpr (std::is_same_v<T, double>) {
    return num(v);
  } else {
    return std::to_string(v);
  }
}

}  // namespace

std::string model_to_yaml(const Model& m) {
  std::ostringstream os;
  os << "# rehab-rig calibration model (docs/FORMATS.md). Written by `rehab calibrate`.\n";
  os << "format: " << quoted(kFormatName) << "\n";
  os << "version: " << Model::kFormatVersion << "\n";
  os << "side: " << to_string(m.side) << "\n";
  os << "rate_hz: " << num(m.rate_hz) << "\n";
  os << "provenance:\n";
  os << "  software_version: " << quoted(m.provenance.software_version) << "\n";
  os << "  created_utc: " << quoted(m.provenance.created_utc) << "\n";
  os << "  command: " << quoted(m.provenance.command) << "\n";
  // A self calibration says so beside its inputs: they hold the other pair's limbs, not the model's side.
  os << "  mirrored: " << (m.provenance.mirrored_from ? "true" : "false") << "\n";
  if (m.provenance.mirrored_from)
    os << "  mirrored_from: " << to_string(*m.provenance.mirrored_from) << "  # the limbs the inputs hold\n";
  os << "  inputs:" << (m.provenance.inputs.empty() ? " []" : "") << "\n";
  for (const auto& in : m.provenance.inputs) {
    os << "    - {path: " << quoted(in.path) << ", format: " << quoted(in.format)
       << ", sha256: " << quoted(in.sha256) << ", cycles_used: " << in.cycles_used
       << ", cycles_rejected: " << in.cycles_rejected << "}\n";
  }
  os << "params:\n";
  os << "  mode: " << to_string(m.params.mode) << "\n";
  std::string group;
  visit_params(m.params, [&](const char* name, const auto& value) {
    const std::string full(name);
    const auto dot = full.find('.');
    const std::string g = full.substr(0, dot);
    if (g != group) {
      os << "  " << g << ":\n";
      group = g;
    }
    os << "    " << full.substr(dot + 1) << ": " << param_text(value) << "\n";
  });
  os << "rate_bounds_deg_s:\n";
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    os << "  " << kChannelNames[c] << ": [" << num(m.rate_bounds[c].lower_deg_s) << ", "
       << num(m.rate_bounds[c].upper_deg_s) << "]\n";
  }
  os << "linear_map:\n  T:";
  matrix(os, "    ", m.map.T);
  os << "  b: " << list(m.map.b) << "\n";
  os << "  residual_mean_deg: " << list(m.map.residual_mean) << "\n";
  os << "  residual_std_deg: " << list(m.map.residual_std) << "\n";
  os << "  condition_number: " << num(m.map.condition_number) << "\n";
  os << "  cycles: " << m.map.cycles << "\n";
  os << "clusters:\n  centroids:";
  matrix(os, "    ", m.cluster_centroids);
  os << "  sizes: " << int_list(m.cluster_sizes) << "\n";
  os << "references:\n";
  os << "  clusters: " << int_list(m.representatives) << "\n";
  os << "  vectors:";  // one row per reference vector ybar_k
  matrix(os, "    ", m.reference_vectors.transpose());
  os << "  condition_number: " << num(m.reference_condition) << "\n";
  os << "  curves:\n";
  for (const auto& c : m.reference_curves) os << "    - " << curve(c) << "\n";
  os << "baseline:\n  mean_curve: " << curve(m.mean_curve) << "\n";
  const WholeCycleMap& w = m.whole_cycle;
  os << "whole_cycle:\n";
  os << "  arm_fourier_order: " << w.arm_order << "\n";
  os << "  range_normalised: " << (w.range_normalised ? "true" : "false") << "\n";
  os << "  lambda: " << num(w.lambda) << "\n";
  os << "  cv_rmse_deg: " << num(w.cv_rmse_deg) << "\n";
  os << "  distance_limit: " << num(w.distance_limit) << "\n";
  os << "  input_mean: " << list(w.input_mean) << "\n";
  os << "  input_scale: " << list(w.input_scale) << "\n";
  os << "  input_min: " << list(w.input_min) << "\n";
  os << "  input_max: " << list(w.input_max) << "\n";
  os << "  output_mean: " << list(w.output_mean) << "\n";
  os << "  weights:";  // one row per input
  matrix(os, "    ", w.weights);
  os << "  neighbours: " << w.neighbours << "\n";
  os << "  neighbour_weight: " << num(w.neighbour_weight) << "\n";
  os << "  calibration_inputs:";  // one row per calibration cycle, standardised
  matrix(os, "    ", w.calibration_z);
  os << "  calibration_targets:";
  matrix(os, "    ", w.calibration_targets);
  const BaselineGuard& g = m.baseline_guard;
  os << "baseline_guard:\n  floor: " << num(g.floor)
     << "\n  distance: " << (g.distance == GuardDistance::kFromNearest ? "from_nearest" : "from_centre")
     << "\n  start: " << num(g.start) << "\n  span: " << num(g.span)
     << "\n  cv_rmse_deg: " << num(g.cv_rmse_deg) << "\n  cv_rmse_off_deg: " << num(g.cv_rmse_off_deg)
     << "\n";
  os << "phase:\n  map: " << list(m.phase_map) << "\n";
  const WholeCyclePlay& play = m.whole_cycle_play;
  os << "whole_cycle_play:\n  indexed_by: " << (play.by_phase ? "phase" : "clock")
     << "\n  folds: " << play.folds << "\n  cv_clock_deg: " << num(play.cv_clock_deg)
     << "\n  cv_phase_deg: " << num(play.cv_phase_deg) << "\n";
  os << "cycles:\n  mean_s: " << num(m.mean_cycle_s) << "\n  std_s: " << num(m.std_cycle_s) << "\n";
  os << "  rejected: {";
  for (std::size_t r = 1; r < kCycleRejectCount; ++r)
    os << (r > 1 ? ", " : "") << to_string(static_cast<CycleReject>(r)) << ": " << m.calibration_rejected[r];
  os << "}\n";
  os << "calibration:\n  features:";
  matrix(os, "    ", m.calibration_features);
  os << "  labels: " << int_list(m.calibration_labels) << "\n";
  if (m.blend) {
    const ModelBlend& b = *m.blend;
    os << "blend:  # played: (1 - self_weight) * prior + self_weight * this model (docs/METHOD.md §11)\n";
    os << "  self_weight: " << num(b.self_weight) << "\n";
    os << "  prior_weight: " << num(1.0 - b.self_weight) << "\n";
    os << "  prior_path: " << quoted(b.prior_path) << "\n";
    os << "  prior_sha256: " << quoted(b.prior_sha256) << "\n";
    os << "  folds: " << quoted(b.folds) << "\n";
    os << "  fold_count: " << b.fold_count << "\n";
    os << "  folds_unfitted: " << b.folds_unfitted << "  # too few cycles to calibrate without the fold\n";
    os << "  cv_concurrent_rmse_deg: {self: " << num(b.cv_self_deg) << ", prior: " << num(b.cv_prior_deg)
       << ", blend: " << num(b.cv_blend_deg) << "}\n";
    // The prior itself, whole, so the file plays on its own and the prior cannot change under it.
    os << "  prior_model: |\n";
    std::istringstream lines(model_to_yaml(*b.prior));
    for (std::string line; std::getline(lines, line);) os << "    " << line << "\n";
  }
  return os.str();
}

namespace {

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(source_ + ": field " + field + ": " + what);
  }

  YAML::Node child(const YAML::Node& parent, const std::string& key, const std::string& field) const {
    if (!parent.IsMap()) fail(field, "expected a mapping");
    YAML::Node n = parent[key];
    if (!n) fail(field, "missing");
    return n;
  }

  template <typename T>
  T scalar(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(field, "expected a single value");
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      fail(field,
           "'" + n.Scalar() + "' is not a valid " + (std::is_same_v<T, std::string> ? "string" : "number"));
    }
  }

  Eigen::VectorXd vector(const YAML::Node& n, const std::string& field, long expected = -1) const {
    if (!n.IsSequence()) fail(field, "expected a list of numbers");
    if (expected >= 0 && static_cast<long>(n.size()) != expected)
      fail(field, "expected " + std::to_string(expected) + " numbers, got " + std::to_string(n.size()));
    Eigen::VectorXd v(static_cast<Eigen::Index>(n.size()));
    for (std::size_t i = 0; i < n.size(); ++i)
      v[static_cast<Eigen::Index>(i)] = scalar<double>(n[i], field + "[" + std::to_string(i) + "]");
    return v;
  }

  std::vector<int> ints(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence()) fail(field, "expected a list of whole numbers");
    std::vector<int> v;
    for (std::size_t i = 0; i < n.size(); ++i)
      v.push_back(scalar<int>(n[i], field + "[" + std::to_string(i) + "]"));
    return v;
  }

  Eigen::MatrixXd matrix(const YAML::Node& n, const std::string& field, long cols, long rows = -1) const {
    if (!n.IsSequence()) fail(field, "expected a list of rows");
    if (rows >= 0 && static_cast<long>(n.size()) != rows)
      fail(field, "expected " + std::to_string(rows) + " rows, got " + std::to_string(n.size()));
    Eigen::MatrixXd m(static_cast<Eigen::Index>(n.size()), cols);
    for (std::size_t r = 0; r < n.size(); ++r)
      m.row(static_cast<Eigen::Index>(r)) =
          vector(n[r], field + "[" + std::to_string(r) + "]", cols).transpose();
    return m;
  }

  LegCurve curve(const YAML::Node& n, const std::string& field) const {
    return LegCurve{series(child(n, "hip", field + ".hip"), field + ".hip"),
                    series(child(n, "knee", field + ".knee"), field + ".knee")};
  }

 private:
  FourierSeries series(const YAML::Node& n, const std::string& field) const {
    const Eigen::VectorXd c = vector(n, field);
    if (c.size() % 2 != 1) fail(field, "a Fourier series needs an odd number (2N+1) of coefficients");
    return FourierSeries(c);
  }

  std::string source_;
};

}  // namespace

Model model_from_yaml(const std::string& text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source_name + ": not valid YAML at line " + std::to_string(e.mark.line + 1) +
                     ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  const Reader r(source_name);
  if (!root.IsMap()) r.fail("(top level)", "expected a mapping; is this a rehab-rig model file?");
  if (r.scalar<std::string>(r.child(root, "format", "format"), "format") != kFormatName)
    r.fail("format", std::string("expected '") + kFormatName + "'; this is not a rehab-rig model file");
  const int version = r.scalar<int>(r.child(root, "version", "version"), "version");
  if (version == 1)
    r.fail("version",
           "file has version 1, from before the phase lock and the nearest-cycle blend; this software reads "
           "version " +
               std::to_string(Model::kFormatVersion) + ": calibrate again with rehab calibrate");
  if (version != Model::kFormatVersion)
    r.fail("version", "file has version " + std::to_string(version) + ", this software reads version " +
                          std::to_string(Model::kFormatVersion));

  Model m;
  const auto side_text = r.scalar<std::string>(r.child(root, "side", "side"), "side");
  const auto side = parse_side(side_text);
  if (!side) r.fail("side", "'" + side_text + "' is not right-arm-left-leg or left-arm-right-leg");
  m.side = *side;
  m.rate_hz = r.scalar<double>(r.child(root, "rate_hz", "rate_hz"), "rate_hz");

  const YAML::Node prov = r.child(root, "provenance", "provenance");
  m.provenance.software_version = r.scalar<std::string>(
      r.child(prov, "software_version", "provenance.software_version"), "provenance.software_version");
  m.provenance.created_utc =
      r.scalar<std::string>(r.child(prov, "created_utc", "provenance.created_utc"), "provenance.created_utc");
  m.provenance.command =
      r.scalar<std::string>(r.child(prov, "command", "provenance.command"), "provenance.command");
  // `mirrored` came with self calibration (issue 15); a model written before it was not mirrored.
  if (const YAML::Node mirrored = prov["mirrored"];
      mirrored && r.scalar<bool>(mirrored, "provenance.mirrored")) {
    const auto from_text = r.scalar<std::string>(r.child(prov, "mirrored_from", "provenance.mirrored_from"),
                                                 "provenance.mirrored_from");
    const auto from = parse_side(from_text);
    if (!from || *from != opposite(m.side))
      r.fail("provenance.mirrored_from", "'" + from_text + "' is not " +
                                             std::string(to_string(opposite(m.side))) +
                                             ", the pair opposite to side " + std::string(to_string(m.side)));
    m.provenance.mirrored_from = *from;
  }
  const YAML::Node inputs = r.child(prov, "inputs", "provenance.inputs");
  if (!inputs.IsSequence()) r.fail("provenance.inputs", "expected a list");
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const std::string f = "provenance.inputs[" + std::to_string(i) + "]";
    InputProvenance in;
    in.path = r.scalar<std::string>(r.child(inputs[i], "path", f + ".path"), f + ".path");
    in.format = r.scalar<std::string>(r.child(inputs[i], "format", f + ".format"), f + ".format");
    in.sha256 = r.scalar<std::string>(r.child(inputs[i], "sha256", f + ".sha256"), f + ".sha256");
    in.cycles_used = r.scalar<int>(r.child(inputs[i], "cycles_used", f + ".cycles_used"), f + ".cycles_used");
    in.cycles_rejected =
        r.scalar<int>(r.child(inputs[i], "cycles_rejected", f + ".cycles_rejected"), f + ".cycles_rejected");
    m.provenance.inputs.push_back(in);
  }

  const YAML::Node params = r.child(root, "params", "params");
  const auto mode_text = r.scalar<std::string>(r.child(params, "mode", "params.mode"), "params.mode");
  const auto mode = parse_mapper_mode(mode_text);
  if (!mode) r.fail("params.mode", "'" + mode_text + "' is not one of " + mapper_mode_names());
  m.params.mode = *mode;
  visit_params(m.params, [&](const char* name, auto& slot) {
    const std::string full(name);
    const auto dot = full.find('.');
    // The hand-over blend came in after version 2 was fixed: a version 2 file without it plays the documented
    // default (it changes no calibrated number, only how the mapper joins one curve to the next).
    if (full.compare(0, dot, "blend") == 0 && params.IsMap() && !params["blend"]) return;
    // And the phase rate's smoothing (the same: how the phase-indexed play advances, no calibrated number).
    if (full == "phase.follow_s" && params.IsMap() && params["phase"].IsMap() && !params["phase"]["follow_s"])
      return;
    // A file from before the choice of play was calibrated without it (whole_cycle_play absent: the clock).
    if (full == "phase.choose_play" && params.IsMap() && params["phase"].IsMap() &&
        !params["phase"]["choose_play"]) {
      slot = 0;
      return;
    }
    // So did the unlike-walker guard: a version 2 file without it was calibrated without one (guard off).
    if (full == "whole_cycle.baseline_guard" && params.IsMap() && params["whole_cycle"].IsMap() &&
        !params["whole_cycle"]["baseline_guard"]) {
      slot = 0;
      return;
    }
    // And the arm offset adaptation: a file without it adapts no offset (the former behaviour).
    if (full == "amplitude.adapt_offset" && params.IsMap() && params["amplitude"].IsMap() &&
        !params["amplitude"]["adapt_offset"]) {
      slot = 0;
      return;
    }
    const YAML::Node group = r.child(params, full.substr(0, dot), "params." + full.substr(0, dot));
    slot = r.scalar<std::decay_t<decltype(slot)>>(r.child(group, full.substr(dot + 1), "params." + full),
                                                  "params." + full);
  });

  const YAML::Node bounds = r.child(root, "rate_bounds_deg_s", "rate_bounds_deg_s");
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const std::string f = std::string("rate_bounds_deg_s.") + kChannelNames[c];
    const Eigen::VectorXd b = r.vector(r.child(bounds, kChannelNames[c], f), f, 2);
    m.rate_bounds[c] = RateBounds{b[0], b[1]};
  }

  const YAML::Node lm = r.child(root, "linear_map", "linear_map");
  m.map.T = r.matrix(r.child(lm, "T", "linear_map.T"), "linear_map.T", 4, 4);
  m.map.b = r.vector(r.child(lm, "b", "linear_map.b"), "linear_map.b", 4);
  m.map.residual_mean = r.vector(r.child(lm, "residual_mean_deg", "linear_map.residual_mean_deg"),
                                 "linear_map.residual_mean_deg", 4);
  m.map.residual_std = r.vector(r.child(lm, "residual_std_deg", "linear_map.residual_std_deg"),
                                "linear_map.residual_std_deg", 4);
  m.map.condition_number = r.scalar<double>(r.child(lm, "condition_number", "linear_map.condition_number"),
                                            "linear_map.condition_number");
  m.map.cycles = r.scalar<int>(r.child(lm, "cycles", "linear_map.cycles"), "linear_map.cycles");

  const YAML::Node cl = r.child(root, "clusters", "clusters");
  m.cluster_centroids = r.matrix(r.child(cl, "centroids", "clusters.centroids"), "clusters.centroids", 8);
  m.cluster_sizes = r.ints(r.child(cl, "sizes", "clusters.sizes"), "clusters.sizes");

  const YAML::Node ref = r.child(root, "references", "references");
  m.representatives = r.ints(r.child(ref, "clusters", "references.clusters"), "references.clusters");
  m.reference_vectors =
      r.matrix(r.child(ref, "vectors", "references.vectors"), "references.vectors", 4, 4).transpose();
  m.reference_condition = r.scalar<double>(r.child(ref, "condition_number", "references.condition_number"),
                                           "references.condition_number");
  const YAML::Node curves = r.child(ref, "curves", "references.curves");
  if (!curves.IsSequence()) r.fail("references.curves", "expected a list");
  for (std::size_t i = 0; i < curves.size(); ++i)
    m.reference_curves.push_back(r.curve(curves[i], "references.curves[" + std::to_string(i) + "]"));
  m.mean_curve = r.curve(r.child(r.child(root, "baseline", "baseline"), "mean_curve", "baseline.mean_curve"),
                         "baseline.mean_curve");

  const YAML::Node wc = r.child(root, "whole_cycle", "whole_cycle");
  WholeCycleMap& w = m.whole_cycle;
  w.arm_order = r.scalar<int>(r.child(wc, "arm_fourier_order", "whole_cycle.arm_fourier_order"),
                              "whole_cycle.arm_fourier_order");
  w.lambda = r.scalar<double>(r.child(wc, "lambda", "whole_cycle.lambda"), "whole_cycle.lambda");
  w.cv_rmse_deg =
      r.scalar<double>(r.child(wc, "cv_rmse_deg", "whole_cycle.cv_rmse_deg"), "whole_cycle.cv_rmse_deg");
  w.distance_limit = r.scalar<double>(r.child(wc, "distance_limit", "whole_cycle.distance_limit"),
                                      "whole_cycle.distance_limit");
  w.range_normalised = r.scalar<bool>(r.child(wc, "range_normalised", "whole_cycle.range_normalised"),
                                      "whole_cycle.range_normalised");
  const long n_inputs = whole_cycle_input_count(w.arm_order, w.range_normalised);
  const long n_outputs = 2 * (2 * static_cast<long>(m.params.reference.fourier_order) + 1);
  w.input_mean =
      r.vector(r.child(wc, "input_mean", "whole_cycle.input_mean"), "whole_cycle.input_mean", n_inputs);
  w.input_scale =
      r.vector(r.child(wc, "input_scale", "whole_cycle.input_scale"), "whole_cycle.input_scale", n_inputs);
  w.input_min =
      r.vector(r.child(wc, "input_min", "whole_cycle.input_min"), "whole_cycle.input_min", n_inputs);
  w.input_max =
      r.vector(r.child(wc, "input_max", "whole_cycle.input_max"), "whole_cycle.input_max", n_inputs);
  w.output_mean =
      r.vector(r.child(wc, "output_mean", "whole_cycle.output_mean"), "whole_cycle.output_mean", n_outputs);
  w.weights =
      r.matrix(r.child(wc, "weights", "whole_cycle.weights"), "whole_cycle.weights", n_outputs, n_inputs);
  w.neighbours = r.scalar<int>(r.child(wc, "neighbours", "whole_cycle.neighbours"), "whole_cycle.neighbours");
  w.neighbour_weight = r.scalar<double>(r.child(wc, "neighbour_weight", "whole_cycle.neighbour_weight"),
                                        "whole_cycle.neighbour_weight");
  w.calibration_z = r.matrix(r.child(wc, "calibration_inputs", "whole_cycle.calibration_inputs"),
                             "whole_cycle.calibration_inputs", n_inputs);
  w.calibration_targets = r.matrix(r.child(wc, "calibration_targets", "whole_cycle.calibration_targets"),
                                   "whole_cycle.calibration_targets", n_outputs, w.calibration_z.rows());

  // A version 2 file from before the unlike-walker guard has no such section: no guard.
  if (const YAML::Node bg = root["baseline_guard"]) {
    BaselineGuard& g = m.baseline_guard;
    g.floor = r.scalar<double>(r.child(bg, "floor", "baseline_guard.floor"), "baseline_guard.floor");
    const auto measure =
        r.scalar<std::string>(r.child(bg, "distance", "baseline_guard.distance"), "baseline_guard.distance");
    if (measure != "from_centre" && measure != "from_nearest")
      r.fail("baseline_guard.distance", "'" + measure + "' is neither from_centre nor from_nearest");
    g.distance = measure == "from_nearest" ? GuardDistance::kFromNearest : GuardDistance::kFromCentre;
    g.start = r.scalar<double>(r.child(bg, "start", "baseline_guard.start"), "baseline_guard.start");
    g.span = r.scalar<double>(r.child(bg, "span", "baseline_guard.span"), "baseline_guard.span");
    g.cv_rmse_deg = r.scalar<double>(r.child(bg, "cv_rmse_deg", "baseline_guard.cv_rmse_deg"),
                                     "baseline_guard.cv_rmse_deg");
    g.cv_rmse_off_deg = r.scalar<double>(r.child(bg, "cv_rmse_off_deg", "baseline_guard.cv_rmse_off_deg"),
                                         "baseline_guard.cv_rmse_off_deg");
  }

  // A file from before the choice of play has no such section: the whole-cycle mode played by the clock.
  if (const YAML::Node play = root["whole_cycle_play"]) {
    WholeCyclePlay& p = m.whole_cycle_play;
    const auto by = r.scalar<std::string>(r.child(play, "indexed_by", "whole_cycle_play.indexed_by"),
                                          "whole_cycle_play.indexed_by");
    if (by != "clock" && by != "phase")
      r.fail("whole_cycle_play.indexed_by", "'" + by + "' is neither clock nor phase");
    p.by_phase = by == "phase";
    p.folds = r.scalar<int>(r.child(play, "folds", "whole_cycle_play.folds"), "whole_cycle_play.folds");
    p.cv_clock_deg = r.scalar<double>(r.child(play, "cv_clock_deg", "whole_cycle_play.cv_clock_deg"),
                                      "whole_cycle_play.cv_clock_deg");
    p.cv_phase_deg = r.scalar<double>(r.child(play, "cv_phase_deg", "whole_cycle_play.cv_phase_deg"),
                                      "whole_cycle_play.cv_phase_deg");
  }

  m.phase_map =
      r.vector(r.child(r.child(root, "phase", "phase"), "map", "phase.map"), "phase.map", kPhaseMapPoints);

  const YAML::Node cy = r.child(root, "cycles", "cycles");
  m.mean_cycle_s = r.scalar<double>(r.child(cy, "mean_s", "cycles.mean_s"), "cycles.mean_s");
  m.std_cycle_s = r.scalar<double>(r.child(cy, "std_s", "cycles.std_s"), "cycles.std_s");
  const YAML::Node rej = r.child(cy, "rejected", "cycles.rejected");
  for (std::size_t k = 1; k < kCycleRejectCount; ++k) {
    const std::string name(to_string(static_cast<CycleReject>(k)));
    m.calibration_rejected[k] =
        r.scalar<int>(r.child(rej, name, "cycles.rejected." + name), "cycles.rejected." + name);
  }
  const YAML::Node cal = r.child(root, "calibration", "calibration");
  m.calibration_features =
      r.matrix(r.child(cal, "features", "calibration.features"), "calibration.features", 8);
  m.calibration_labels = r.ints(r.child(cal, "labels", "calibration.labels"), "calibration.labels");

  if (const YAML::Node bl = root["blend"]) {  // absent in files from before the blend: the model alone
    ModelBlend b;
    b.self_weight = r.scalar<double>(r.child(bl, "self_weight", "blend.self_weight"), "blend.self_weight");
    b.prior_path = r.scalar<std::string>(r.child(bl, "prior_path", "blend.prior_path"), "blend.prior_path");
    b.prior_sha256 =
        r.scalar<std::string>(r.child(bl, "prior_sha256", "blend.prior_sha256"), "blend.prior_sha256");
    b.folds = r.scalar<std::string>(r.child(bl, "folds", "blend.folds"), "blend.folds");
    b.fold_count = r.scalar<int>(r.child(bl, "fold_count", "blend.fold_count"), "blend.fold_count");
    b.folds_unfitted =
        r.scalar<int>(r.child(bl, "folds_unfitted", "blend.folds_unfitted"), "blend.folds_unfitted");
    const YAML::Node cv = r.child(bl, "cv_concurrent_rmse_deg", "blend.cv_concurrent_rmse_deg");
    b.cv_self_deg = r.scalar<double>(r.child(cv, "self", "blend.cv_concurrent_rmse_deg.self"),
                                     "blend.cv_concurrent_rmse_deg.self");
    b.cv_prior_deg = r.scalar<double>(r.child(cv, "prior", "blend.cv_concurrent_rmse_deg.prior"),
                                      "blend.cv_concurrent_rmse_deg.prior");
    b.cv_blend_deg = r.scalar<double>(r.child(cv, "blend", "blend.cv_concurrent_rmse_deg.blend"),
                                      "blend.cv_concurrent_rmse_deg.blend");
    const auto prior_text =
        r.scalar<std::string>(r.child(bl, "prior_model", "blend.prior_model"), "blend.prior_model");
    b.prior = std::make_shared<const Model>(model_from_yaml(prior_text, source_name + ": blend.prior_model"));
    m.blend = std::move(b);
  }

  try {
    validate(m);
  } catch (const InputError& e) {
    throw InputError(source_name + ": " + e.what());
  }
  m.whole_cycle.index_neighbours();  // validated, so finite: the runtime nearest-cycle search
  return m;
}

void save_model(const Model& model, const std::string& path) {
  validate(model);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    require(static_cast<bool>(out), path + ": cannot open for writing");
    out << model_to_yaml(model);
    out.flush();
    require(static_cast<bool>(out), path + ": write failed");
  }
  // Write-then-rename: a crash never leaves a half-written model where a good one was.
  require(std::rename(tmp.c_str(), path.c_str()) == 0, path + ": cannot replace the file");
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Model load_model(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  require(static_cast<bool>(in), path + ": cannot open the model file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return model_from_yaml(ss.str(), path);
}

}  // namespace rehab::io
