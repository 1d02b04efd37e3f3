#include "rehab/report/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "rehab/core/cycles.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/paper_figures.hpp"
#include "rehab/core/played_cycles.hpp"
#include "rehab/core/rate_filter.hpp"

namespace rehab::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kCycleSamples = 200;  // points per drawn cycle curve: smooth at figure size
const char* const kFeatureNames[4] = {"y1 hip trough", "y2 hip peak", "y3 knee peak", "y4 knee trough"};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string file_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Every mode keeps one colour and dash in every figure; the real (recorded) leg is always black.
Series mode_series(MapperMode mode, std::string label) {
  const auto& modes = all_mapper_modes();
  const auto index = static_cast<std::size_t>(std::find(modes.begin(), modes.end(), mode) - modes.begin());
  Series s;
  s.label = std::move(label);
  s.color = series_color(index);
  s.line = index % 2 == 0 ? LineStyle::kSolid : LineStyle::kDashed;
  return s;
}

void add_point(Series& s, double x, double y) {
  s.x.push_back(x);
  s.y.push_back(y);
}

void add_break(Series& s) { add_point(s, kNaN, kNaN); }

std::string mode_name(MapperMode mode) { return std::string(to_string(mode)); }

// Dotted vertical lines at the start of every accepted arm cycle: where each compared cycle begins.
std::vector<RefLine> cycle_starts(const TrialRun& run) {
  std::vector<RefLine> lines;
  for (const MappedCycle& mc : run.mapped) {
    RefLine l;
    l.horizontal = false;
    l.value = mc.span.t_begin;
    l.line = LineStyle::kDotted;
    l.line_width = 1;
    l.label = lines.empty() ? "start of an accepted arm cycle" : "";
    lines.push_back(l);
  }
  return lines;
}

Series channel_series(const Trial& t, Channel c, std::string label, Color color, LineStyle style, int width) {
  Series s;
  s.label = std::move(label);
  s.color = color;
  s.line = style;
  s.line_width = width;
  s.x = t.time_s;
  s.y = t.angle(c);
  return s;
}

// A run's setpoints as played at t (no shift), broken where the mapper holds (invalid setpoints).
Series setpoint_series(const TrialRun& run, bool hip, Series s) {
  for (const LegSetpoint& sp : run.setpoints) {
    if (sp.valid)
      add_point(s, sp.t, hip ? sp.hip_deg : sp.knee_deg);
    else
      add_break(s);
  }
  return s;
}

// A Fourier curve over one cycle, x in % of the cycle.
Series cycle_series(const FourierSeries& fs, Series s) {
  for (int i = 0; i <= kCycleSamples; ++i) {
    const double u = static_cast<double>(i) / kCycleSamples;
    add_point(s, 100.0 * u, fs.evaluate(u));
  }
  return s;
}

}  // namespace

Figure rate_filter_figure(const SessionTrial& st) {
  const Trial& t = *st.ref.trial;
  const Model& model = *st.ref.model;
  const auto masks = usable_masks(t, model.rate_bounds, model.params.rate_filter);
  Figure f;
  f.title = "1. Rate of change of each joint angle and the band-pass filter - " + file_name(st.ref.path);
  f.rows = 2;
  f.cols = 2;
  f.footnote =
      "Rate = backward difference of the angle. A sample whose rate (against the last accepted sample) "
      "lies outside the band is a disturbance: never used as a feature.";
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const std::vector<double> rates = backward_rates(t.angles_deg[c], t.rate_hz);
    Panel p;
    p.title = std::string(kChannelNames[c]) + (c < 2 ? " (arm)" : " (leg)");
    p.x.label = "time (s)";
    p.x.tight = true;
    p.y.label = "rate of change (°/s)";
    Series rate;
    rate.label = "rate of change";
    rate.color = okabe_ito::kBlue;
    rate.x = t.time_s;
    rate.y = rates;
    Series rejected;
    rejected.color = okabe_ito::kVermillion;
    rejected.line = LineStyle::kNone;
    rejected.marker = Marker::kCross;
    rejected.marker_radius = 5;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (!masks[c][i] && std::isfinite(t.angles_deg[c][i]) && std::isfinite(rates[i]))
        add_point(rejected, t.time_s[i], rates[i]);
    rejected.label = "rejected sample (" + std::to_string(rejected.x.size()) + ")";
    p.series = {rate, rejected};
    const RateBounds& b = model.rate_bounds[c];
    RefLine lo{true,
               b.lower_deg_s,
               "band [" + fmt("%.0f", b.lower_deg_s) + ", " + fmt("%.0f", b.upper_deg_s) + "] °/s",
               okabe_ito::kBlack,
               LineStyle::kDashed,
               2};
    RefLine hi{true, b.upper_deg_s, "", okabe_ito::kBlack, LineStyle::kDashed, 2};
    p.lines = {lo, hi};
    f.panels.push_back(p);
  }
  return f;
}

Figure feature_figure(const Model& m) {
  require(
      m.calibration_features.rows() > 0 && m.calibration_features.cols() == 8 &&
          static_cast<Eigen::Index>(m.calibration_labels.size()) == m.calibration_features.rows(),
      "model: calibration_features / calibration_labels are missing or inconsistent: cannot draw figure 2");
  struct View {
    int x, y;
    const char *title, *x_label, *y_label;
  };
  const View views[4] = {
      {0, 1, "arm: shoulder", "x1 shoulder trough (°)", "x2 shoulder peak (°)"},
      {2, 3, "arm: elbow", "x3 elbow trough (°)", "x4 elbow peak (°)"},
      {4, 5, "leg: hip", "y1 hip trough (°)", "y2 hip peak (°)"},
      {7, 6, "leg: knee", "y4 knee trough (°)", "y3 knee peak (°)"},
  };
  const std::size_t k = m.cluster_sizes.size();
  Figure f;
  f.title =
      "2. Feature vectors of the calibration cycles, coloured by k-means cluster (k = " + std::to_string(k) +
      ", " + std::to_string(m.calibration_features.rows()) + " cycles)";
  f.rows = 2;
  f.cols = 2;
  f.shared_legend = true;
  f.footnote =
      "Each point is one gait cycle's trough/peak pair. Large outlined diamonds R1-R4: centres of the 4 "
      "representative clusters, whose mean leg vectors are the reference vectors.";
  const Marker shapes[4] = {Marker::kCircle, Marker::kSquare, Marker::kTriangle, Marker::kDiamond};
  for (int v = 0; v < 4; ++v) {
    Panel p;
    p.title = views[v].title;
    p.x.label = views[v].x_label;
    p.y.label = views[v].y_label;
    for (std::size_t c = 0; c < k; ++c) {
      Series s;
      s.color = category_color(c);
      s.line = LineStyle::kNone;
      s.marker = shapes[(c + c / 8) % 4];
      s.marker_radius = 4;
      const auto ref = std::find(m.representatives.begin(), m.representatives.end(), static_cast<int>(c));
      if (v == 0)  // one legend, in the first panel
        s.label =
            "cluster " + std::to_string(c + 1) + " (" + std::to_string(m.cluster_sizes[c]) + ")" +
            (ref != m.representatives.end() ? " = R" + std::to_string(ref - m.representatives.begin() + 1)
                                            : "");
      for (Eigen::Index i = 0; i < m.calibration_features.rows(); ++i)
        if (m.calibration_labels[static_cast<std::size_t>(i)] == static_cast<int>(c))
          add_point(s, m.calibration_features(i, views[v].x), m.calibration_features(i, views[v].y));
      p.series.push_back(s);
    }
    for (std::size_t j = 0; j < m.representatives.size(); ++j) {
      const auto c = static_cast<std::size_t>(m.representatives[j]);
      Series centre;
      centre.color = category_color(c);
      centre.line = LineStyle::kNone;
      centre.marker = Marker::kDiamond;
      centre.marker_radius = 9;
      centre.outlined = true;
      add_point(centre, m.cluster_centroids(static_cast<Eigen::Index>(c), views[v].x),
                m.cluster_centroids(static_cast<Eigen::Index>(c), views[v].y));
      p.series.push_back(centre);
      p.notes.push_back({centre.x[0], centre.y[0], "R" + std::to_string(j + 1), okabe_ito::kBlack});
    }
    f.panels.push_back(p);
  }
  return f;
}

Figure reference_curves_figure(const Model& m, const CalibrationCurves& members) {
  require(!m.reference_curves.empty() && m.reference_curves.size() == m.representatives.size(),
          "model: reference curves missing or not one per representative: cannot draw figure 3");
  for (int c : m.representatives)
    require(c >= 0 && static_cast<std::size_t>(c) < m.cluster_sizes.size(),
            "model: representative cluster " + std::to_string(c) + " does not exist: cannot draw figure 3");
  require(members.hip.size() == members.knee.size() &&
              (members.hip.empty() || members.hip.size() == m.calibration_labels.size()),
          "figure 3: calibration curves do not match the model's calibration cycles");
  Figure f;
  f.title = "3. Reference curves of the representative clusters: mean cycle and its Fourier fit";
  f.cols = 2;
  f.footnote =
      "x: arm cycle (%), 0 = the arm event (the shoulder swings forward through mid-range), not foot strike. "
      "Dots: the cluster's mean curve; line: its Fourier fit (order " +
      std::to_string(m.params.reference.fourier_order) + ").";
  for (int joint = 0; joint < 2; ++joint) {
    Panel p;
    p.title = joint == 0 ? "hip" : "knee";
    p.x.label = "arm cycle (%)";
    p.y.label = std::string(joint == 0 ? "hip" : "knee") + " flexion (°)";
    p.x.min = 0.0;
    p.x.max = 100.0;
    for (std::size_t j = 0; j < m.reference_curves.size(); ++j) {
      const int cluster = m.representatives[j];
      const FourierSeries& fs = joint == 0 ? m.reference_curves[j].hip : m.reference_curves[j].knee;
      Series fit;
      fit.color = category_color(static_cast<std::size_t>(cluster));
      fit.label = "R" + std::to_string(j + 1) + " (cluster " + std::to_string(cluster + 1) + ", " +
                  std::to_string(m.cluster_sizes[static_cast<std::size_t>(cluster)]) + " cycles)";
      fit = cycle_series(fs, fit);
      if (!members.hip.empty()) {
        Series mean;
        mean.color = fit.color;
        mean.line = LineStyle::kNone;
        mean.marker = Marker::kCircle;
        mean.marker_radius = 3;
        const auto& curves = joint == 0 ? members.hip : members.knee;
        Eigen::VectorXd sum = Eigen::VectorXd::Zero(curves.front().size());
        int n = 0;
        for (std::size_t i = 0; i < curves.size(); ++i)
          if (m.calibration_labels[i] == cluster) {
            sum += curves[i];
            ++n;
          }
        for (Eigen::Index i = 0; i < sum.size() && n > 0; i += 2)  // every other point: dots stay apart
          add_point(mean, 100.0 * static_cast<double>(i) / static_cast<double>(sum.size()), sum[i] / n);
        p.series.push_back(mean);
      }
      p.series.push_back(fit);
    }
    Series base;
    base.label = "all cycles (baseline's curve)";
    base.color = okabe_ito::kBlack;
    base.line = LineStyle::kDashed;
    p.series.push_back(cycle_series(joint == 0 ? m.mean_curve.hip : m.mean_curve.knee, base));
    f.panels.push_back(p);
  }
  if (members.hip.empty())
    f.footnote =
        "x: arm cycle (%), 0 = the arm event. Lines: Fourier fits stored in the model (the calibration "
        "trials are not in this session, so the mean curves are not shown).";
  return f;
}

Figure self_reference_figure(const Model& self, const Model* population, const CalibrationCurves& members) {
  require(self.provenance.mirrored_from.has_value(),
          "figure 3s: the model was not calibrated mirrored (it is not a self model)");
  if (population != nullptr)
    require(population->side == self.side, "figure 3s: the population model is for " +
                                               std::string(to_string(population->side)) +
                                               ", the self model for " + std::string(to_string(self.side)));
  require(members.hip.size() == members.knee.size(), "figure 3s: calibration curves of unequal counts");
  const std::string from(to_string(*self.provenance.mirrored_from));
  Figure f;
  f.title = "3s. The patient's healthy leg, mirrored (self), beside the population's reference curves";
  f.cols = 2;
  f.shared_legend = true;
  f.footnote = "x: arm cycle (%), 0 = the arm event. Self: learned from the " + from +
               " pair, played on the " + std::string(to_string(self.side)) +
               " side (docs/METHOD.md §11). Thick: mean curves.";
  for (int joint = 0; joint < 2; ++joint) {
    const bool hip = joint == 0;
    Panel p;
    p.title = hip ? "hip" : "knee";
    p.x.label = "arm cycle (%)";
    p.y.label = std::string(hip ? "hip" : "knee") + " flexion (°)";
    p.x.min = 0.0;
    p.x.max = 100.0;
    const auto& curves = hip ? members.hip : members.knee;
    for (std::size_t i = 0; i < curves.size(); ++i) {
      Series c;
      c.label = i == 0 ? "healthy-leg cycles, mirrored (" + std::to_string(curves.size()) + ")" : "";
      c.color = okabe_ito::kSkyBlue;
      c.line_width = 1;
      const auto n = static_cast<double>(curves[i].size());
      for (Eigen::Index k = 0; k < curves[i].size(); ++k)
        add_point(c, 100.0 * static_cast<double>(k) / n, curves[i][k]);
      p.series.push_back(c);
    }
    auto add_model = [&](const Model& m, const std::string& name, Color refs, Color mean) {
      for (std::size_t j = 0; j < m.reference_curves.size(); ++j) {
        Series r;
        r.label =
            j == 0 ? name + " reference curves (" + std::to_string(m.reference_curves.size()) + ")" : "";
        r.color = refs;
        r.line = LineStyle::kDashed;
        p.series.push_back(cycle_series(hip ? m.reference_curves[j].hip : m.reference_curves[j].knee, r));
      }
      Series s;
      s.label = name + " mean curve";
      s.color = mean;
      s.line_width = 4;
      p.series.push_back(cycle_series(hip ? m.mean_curve.hip : m.mean_curve.knee, s));
    };
    if (population != nullptr)
      add_model(*population, "population", okabe_ito::kOrange, okabe_ito::kVermillion);
    add_model(self, "self", okabe_ito::kBlue, okabe_ito::kBlue);
    if (population != nullptr && self.blend && self.blend->self_weight > 0.0 &&
        self.blend->self_weight < 1.0) {
      const double w = self.blend->self_weight;
      const FourierSeries& a = hip ? population->mean_curve.hip : population->mean_curve.knee;
      const FourierSeries& b = hip ? self.mean_curve.hip : self.mean_curve.knee;
      Series mix;
      mix.label = "blend of the two mean curves (self weight " + fmt("%.2g", w) + ")";
      mix.color = okabe_ito::kBluishGreen;
      mix.line_width = 3;
      mix.line = LineStyle::kDashed;
      for (int i = 0; i <= kCycleSamples; ++i) {
        const double u = static_cast<double>(i) / kCycleSamples;
        add_point(mix, 100.0 * u, (1.0 - w) * a.evaluate(u) + w * b.evaluate(u));
      }
      p.series.push_back(mix);
    }
    f.panels.push_back(p);
  }
  return f;
}

namespace {

// A mode's output over the featured trial, translated back one cycle: the curve restored from arm cycle i,
// drawn over cycle i (exactly the samples Table II scores); breaks between cycles.
Series restored_series(const TrialRun& run, bool hip, Series s) {
  std::map<long, const MappedCycle*> by_id;
  for (const MappedCycle& mc : run.mapped) by_id[mc.id] = &mc;
  long current = -2;
  for (const LegSetpoint& sp : run.setpoints) {
    const auto it = by_id.find(sp.source_cycle);
    if (!sp.valid || it == by_id.end()) continue;
    const MappedCycle& mc = *it->second;
    const double tau = sp.t - mc.start_t;
    if (tau < 0.0 || tau >= mc.span.duration()) continue;  // not scored: not drawn
    if (sp.source_cycle != current) add_break(s);
    current = sp.source_cycle;
    add_point(s, mc.span.t_begin + tau, hip ? sp.hip_deg : sp.knee_deg);
  }
  return s;
}

Panel restoration_panel(bool hip, std::string title) {
  Panel p;
  p.title = std::move(title);
  p.x.label = "time (s)";
  p.x.tight = true;
  p.y.label = std::string(hip ? "hip" : "knee") + " flexion (°)";
  return p;
}

}  // namespace

Figure restoration_figure(const SessionTrial& st, MapperMode primary) {
  const Trial& t = *st.ref.trial;
  Figure f;
  f.title = "4. Restored vs real leg, output translated back one cycle - " + file_name(st.ref.path);
  f.rows = 2;
  f.shared_legend = true;
  f.footnote =
      "The leading mode and the baseline; every other mode in figure 4b. The curve restored from arm cycle i "
      "plays during cycle i+1; here it is moved back onto cycle i, exactly as Table II scores it.";
  for (Channel c : {Channel::kHip, Channel::kKnee}) {
    const bool hip = c == Channel::kHip;
    Panel p = restoration_panel(hip, hip ? "hip" : "knee");
    p.series.push_back(channel_series(t, c, "real leg (recorded)", okabe_ito::kBlack, LineStyle::kSolid, 3));
    for (MapperMode mode : {primary, MapperMode::kBaseline}) {
      if (mode == MapperMode::kBaseline && primary == MapperMode::kBaseline) continue;
      p.series.push_back(restored_series(
          st.runs.at(mode), hip,
          mode_series(mode, mode_name(mode) + (mode == primary ? " output (leading mode)" : " output"))));
    }
    p.lines = cycle_starts(st.runs.at(primary));
    f.panels.push_back(p);
  }
  return f;
}

Figure restoration_modes_figure(const SessionTrial& st, MapperMode primary) {
  const Trial& t = *st.ref.trial;
  std::vector<MapperMode> others;
  for (MapperMode mode : all_mapper_modes())
    if (mode != primary && mode != MapperMode::kBaseline && st.runs.count(mode)) others.push_back(mode);
  require(!others.empty(), "figure 4b: no mode besides the leading one and the baseline");
  Figure f;
  f.title = "4b. Every other mode, restored vs real leg - " + file_name(st.ref.path);
  f.rows = 2;
  f.cols = static_cast<int>(others.size());
  f.footnote =
      "Small multiples on shared axes: black = the real leg, colour = the mode's output, as figure 4.";
  for (Channel c : {Channel::kHip, Channel::kKnee}) {
    const bool hip = c == Channel::kHip;
    // Shared y range over the small multiples, so that they compare at a glance.
    double lo = INFINITY, hi = -INFINITY;
    std::vector<Panel> row;
    for (MapperMode mode : others) {
      Panel p = restoration_panel(hip, mode_name(mode) + (hip ? ": hip" : ": knee"));
      p.series.push_back(channel_series(t, c, "", okabe_ito::kBlack, LineStyle::kSolid, 2));
      p.series.push_back(restored_series(st.runs.at(mode), hip, mode_series(mode, "")));
      for (const Series& s : p.series)
        for (double v : s.y)
          if (std::isfinite(v)) {
            lo = std::min(lo, v);
            hi = std::max(hi, v);
          }
      row.push_back(p);
    }
    for (Panel& p : row) {
      if (std::isfinite(lo)) {
        const Ticks ticks = nice_ticks(lo, hi > lo ? hi : lo + 1.0, 4);
        p.y.min = ticks.values.front();
        p.y.max = ticks.values.back();
      }
      f.panels.push_back(p);
    }
  }
  return f;
}

Figure arm_leg_figure(const SessionTrial& st, MapperMode primary) {
  const Trial& t = *st.ref.trial;
  const TrialRun& run = st.runs.at(primary);
  Figure f;
  f.title = "5. Arm and the leg the rig plays, in real time (no shift) - " + file_name(st.ref.path);
  f.rows = 3;
  f.shared_legend = true;
  f.footnote = "Triangles: shoulder peak of each arm cycle, and peak of the hip curve played (" +
               mode_name(primary) + ") - Table III output is the time between them within a cycle.";
  Panel arm;
  arm.title = "driving arm (recorded)";
  arm.x.label = "time (s)";
  arm.x.tight = true;
  arm.y.label = "flexion (°)";
  arm.series.push_back(
      channel_series(t, Channel::kShoulder, "shoulder", okabe_ito::kBlack, LineStyle::kSolid, 2));
  arm.series.push_back(channel_series(t, Channel::kElbow, "elbow", kGrey, LineStyle::kSolid, 2));
  Series shoulder_peaks;
  shoulder_peaks.label = "shoulder peak";
  shoulder_peaks.color = okabe_ito::kOrange;
  shoulder_peaks.line = LineStyle::kNone;
  shoulder_peaks.marker = Marker::kTriangle;
  shoulder_peaks.marker_radius = 7;
  shoulder_peaks.outlined = true;
  for (const MappedCycle& mc : run.mapped)
    add_point(shoulder_peaks, mc.span.t_begin + mc.arm.phase[1] * mc.span.duration(), mc.arm.value[1]);
  arm.series.push_back(shoulder_peaks);
  arm.lines = cycle_starts(run);
  f.panels.push_back(arm);

  for (Channel c : {Channel::kHip, Channel::kKnee}) {
    const bool hip = c == Channel::kHip;
    Panel p;
    p.title = std::string(hip ? "hip" : "knee") + " as played by the rig";
    p.x.label = "time (s)";
    p.x.tight = true;
    p.y.label = std::string(hip ? "hip" : "knee") + " flexion (°)";
    p.series.push_back(channel_series(t, c, hip ? "real leg (recorded)" : "", kGrey, LineStyle::kSolid, 2));
    for (const auto& [mode, mode_run] : st.runs)  // one legend, in the hip panel
      p.series.push_back(
          setpoint_series(mode_run, hip, mode_series(mode, hip ? mode_name(mode) + " setpoints" : "")));
    if (hip) {
      Series peaks = shoulder_peaks;
      peaks.label = "played hip peak (" + mode_name(primary) + ")";
      peaks.x.clear();
      peaks.y.clear();
      std::map<long, std::pair<double, double>> best;  // source cycle -> (t, hip)
      for (const LegSetpoint& sp : run.setpoints) {
        if (!sp.valid) continue;
        auto [it, fresh] = best.emplace(sp.source_cycle, std::make_pair(sp.t, sp.hip_deg));
        if (!fresh && sp.hip_deg > it->second.second) it->second = {sp.t, sp.hip_deg};
      }
      for (const auto& [id, pt] : best) add_point(peaks, pt.first, pt.second);
      p.series.push_back(peaks);
    }
    p.lines = cycle_starts(run);
    if (!p.lines.empty()) p.lines.front().label.clear();  // named in the arm panel
    f.panels.push_back(p);
  }
  return f;
}

Figure played_models_figure(const Trial& trial, const std::string& trial_path,
                            const std::vector<std::string>& labels,
                            const std::vector<const TrialRun*>& runs) {
  require(labels.size() == runs.size() && !runs.empty(), "figure C: one label per run, and at least one run");
  Figure f;
  f.title = "C. The models played on " + file_name(trial_path) + " against the measured leg (no shift)";
  f.rows = 2;
  f.shared_legend = true;
  f.footnote =
      "What the rig plays at t with each model, beside the leg measured at t: the played error compares "
      "exactly these. Gaps: the mapper holds (before its first restored cycle).";
  for (Channel c : {Channel::kHip, Channel::kKnee}) {
    const bool hip = c == Channel::kHip;
    Panel p = restoration_panel(hip, hip ? "hip" : "knee");
    p.series.push_back(channel_series(trial, c, "measured leg", okabe_ito::kBlack, LineStyle::kSolid, 3));
    for (std::size_t i = 0; i < runs.size(); ++i) {
      Series s;
      s.label = labels[i];
      s.color = series_color(i);
      s.line = i % 2 == 0 ? LineStyle::kSolid : LineStyle::kDashed;
      p.series.push_back(setpoint_series(*runs[i], hip, s));
    }
    f.panels.push_back(p);
  }
  return f;
}

Figure cycle_error_figure(const Session& session) {
  // x: one position per cycle, trial after trial in input order, so the modes line up; a cycle is keyed by
  // its arm start time, the same in the played error (every closed cycle) and in Table II (scored ones).
  struct TrialCycles {
    std::map<MapperMode, std::vector<PlayedCycle>> played;
    std::map<double, int> x;  // t_begin -> position
  };
  std::vector<TrialCycles> per_trial(session.trials.size());
  int next = 1;
  for (std::size_t i = 0; i < session.trials.size(); ++i) {
    const SessionTrial& st = session.trials[i];
    std::set<double> starts;
    for (const auto& [mode, run] : st.runs) {
      per_trial[i].played[mode] = played_cycles(*st.ref.trial, run);
      for (const PlayedCycle& c : per_trial[i].played[mode]) starts.insert(c.t_begin_s);
    }
    for (const auto& [mode, sum] : session.summaries)
      for (const CycleScore& c : sum.cycles)
        if (c.trial == st.ref.trial->name) starts.insert(c.t_begin_s);
    for (double t : starts) per_trial[i].x[t] = next++;
  }
  require(next > 1, "figure 6a: no cycle was played or scored");
  Figure f;
  f.title = "6a. Error of every cycle over the session (" + std::to_string(next - 1) + " cycles, " +
            std::to_string(session.trials.size()) + " trials)";
  f.rows = 3;
  f.shared_legend = true;
  f.footnote =
      "Trials in input order, separated by vertical lines; the worst trials (leading mode's played error) "
      "are named. Played: setpoint at t − real leg at t. Phase: Table II, restored − real knee-peak time.";

  // The worst trials, by the leading mode's mean played RMSE (hip and knee) over their cycles.
  std::vector<std::pair<double, std::size_t>> badness;
  for (std::size_t i = 0; i < per_trial.size(); ++i) {
    const auto& cycles = per_trial[i].played[session.primary];
    if (cycles.empty()) continue;
    double sum = 0.0;
    for (const PlayedCycle& c : cycles) sum += (c.hip_rmse_deg + c.knee_rmse_deg) / 2.0;
    badness.push_back({sum / static_cast<double>(cycles.size()), i});
  }
  std::sort(badness.rbegin(), badness.rend());
  const std::size_t named = per_trial.size() > 1 ? std::min<std::size_t>(3, badness.size()) : 0;

  for (int r = 0; r < 3; ++r) {
    Panel p;
    p.title = r == 0   ? "played hip RMSE per cycle (the figure of merit)"
              : r == 1 ? "played knee RMSE per cycle"
                       : "phase error per cycle (Table II, output translated back one cycle)";
    p.x.label = "cycle number in the session";
    p.x.tight = true;
    p.x.min = 0.5;
    p.x.max = next - 0.5;
    p.y.label = r == 0 ? "hip RMSE (°)" : r == 1 ? "knee RMSE (°)" : "phase error (% of cycle)";
    p.y.include_zero = true;
    for (const auto& [mode, sum] : session.summaries) {
      std::string label;
      if (r == 0)  // one legend, in the first panel: the session's played error of each mode
        label = mode_name(mode) + ": hip " + fmt("%.2f", sum.hip_concurrent.rmse_deg) + "°, knee " +
                fmt("%.2f", sum.knee_concurrent.rmse_deg) + "°";
      Series line = mode_series(mode, label);
      line.line_width = 1;
      line.marker = Marker::kCircle;
      line.marker_radius = 3;
      for (std::size_t i = 0; i < per_trial.size(); ++i) {
        std::vector<std::pair<int, double>> pts;
        if (r < 2) {
          for (const PlayedCycle& c : per_trial[i].played[mode])
            pts.push_back({per_trial[i].x.at(c.t_begin_s), r == 0 ? c.hip_rmse_deg : c.knee_rmse_deg});
        } else {
          for (const CycleScore& c : sum.cycles)
            if (c.trial == session.trials[i].ref.trial->name)
              pts.push_back({per_trial[i].x.at(c.t_begin_s), c.phase_error_pct});
        }
        std::sort(pts.begin(), pts.end());
        // Lines join only neighbouring cycles of one trial; a cycle left out breaks the line.
        for (std::size_t k = 0; k < pts.size(); ++k) {
          if (k == 0 || pts[k].first != pts[k - 1].first + 1) add_break(line);
          add_point(line, pts[k].first, pts[k].second);
        }
      }
      p.series.push_back(line);
    }
    for (std::size_t i = 1; i < per_trial.size(); ++i) {
      if (per_trial[i].x.empty()) continue;
      RefLine boundary{false, per_trial[i].x.begin()->second - 0.5, "", kGrey, LineStyle::kSolid, 1};
      if (r == 0 && p.lines.empty()) boundary.label = "trial boundary";
      p.lines.push_back(boundary);
    }
    if (r == 2) p.lines.push_back({true, 0.0, "", okabe_ito::kBlack, LineStyle::kSolid, 1});
    if (r == 0) {
      for (std::size_t k = 0; k < named; ++k) {
        const std::size_t i = badness[k].second;
        double top = -INFINITY;
        for (const PlayedCycle& c : per_trial[i].played[session.primary]) top = std::max(top, c.hip_rmse_deg);
        const double middle = (per_trial[i].x.begin()->second + per_trial[i].x.rbegin()->second) / 2.0;
        p.notes.push_back({middle, top, file_name(session.trials[i].ref.path), okabe_ito::kVermillion});
      }
    }
    f.panels.push_back(p);
  }
  return f;
}

Figure residual_figure(const std::vector<Eigen::Vector4d>& residuals) {
  require(!residuals.empty(), "figure 6b: no scored cycles, so no Table I residuals to draw");
  Figure f;
  f.title = "6b. Table I: residuals y' - y of the linear map over the session's cycles (" +
            std::to_string(residuals.size()) + " cycles)";
  f.rows = 2;
  f.cols = 2;
  f.footnote =
      "y' = T x + b from the arm's troughs and peaks, y = the real leg's. Dashed: the paper's Table I spread "
      "as a normal law, scaled to the same number of cycles.";
  for (int j = 0; j < 4; ++j) {
    std::vector<double> v;
    for (const auto& r : residuals) v.push_back(r[j]);
    double mean = 0.0, ss = 0.0, reach = 3.0 * paper::kTable1Std[j];
    for (double x : v) mean += x / static_cast<double>(v.size());
    for (double x : v) {
      ss += (x - mean) * (x - mean);
      reach = std::max(reach, std::abs(x));
    }
    const double sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
    const int bins = 24;
    Series h = histogram(v, bins, "ours: mean " + fmt("%.2f", mean) + ", std " + fmt("%.2f", sd) + "°",
                         okabe_ito::kSkyBlue, -reach, reach);
    Series law;
    law.label = "paper: std " + fmt("%.2f", paper::kTable1Std[j]) + "°";
    law.color = okabe_ito::kBlack;
    law.line = LineStyle::kDashed;
    const double width = 2.0 * reach / bins, s = paper::kTable1Std[j], mu = paper::kTable1Mean[j];
    for (int i = 0; i <= 200; ++i) {
      const double x = -reach + 2.0 * reach * i / 200.0;
      add_point(law, x,
                static_cast<double>(v.size()) * width * std::exp(-0.5 * std::pow((x - mu) / s, 2)) /
                    (s * std::sqrt(2.0 * M_PI)));
    }
    Panel p;
    p.title = kFeatureNames[j];
    p.x.label = "residual y′ − y (°)";
    p.y.label = "cycles";
    p.series = {h, law};
    p.lines.push_back({false, 0.0, "", okabe_ito::kBlack, LineStyle::kSolid, 1});
    f.panels.push_back(p);
  }
  return f;
}

Figure progress_figure(const std::vector<SessionProgress>& sessions, MapperMode primary) {
  require(!sessions.empty(), "progress figure: no sessions");
  Figure f;
  f.title = "P. Progress over " + std::to_string(sessions.size()) +
            " sessions: played error, cycles, stops, clamps";
  f.rows = 2;
  f.cols = 2;
  f.shared_legend = true;
  f.footnote =
      "x: session number in time order (dates in the table below). Played error: what the rig played at t "
      "against the real leg at t. Missing points: no data (n/a).";
  auto panel = [&](std::string title, std::string y) {
    Panel p;
    p.title = std::move(title);
    p.x.label = "session";
    p.x.min = 0.5;
    p.x.max = static_cast<double>(sessions.size()) + 0.5;
    p.y.label = std::move(y);
    p.y.include_zero = true;
    return p;
  };
  auto line = [&](std::string label, Color c, LineStyle style, Marker m, auto value) {
    Series s;
    s.label = std::move(label);
    s.color = c;
    s.line = style;
    s.marker = m;
    s.marker_radius = 5;
    for (std::size_t i = 0; i < sessions.size(); ++i)
      add_point(s, static_cast<double>(i + 1), value(sessions[i]));
    return s;
  };
  auto rmse = [](const JointError& e) { return e.samples == 0 ? kNaN : e.rmse_deg; };
  Panel err = panel("played RMSE per session", "played RMSE (°)");
  err.series.push_back(line("hip, " + mode_name(primary), okabe_ito::kBlue, LineStyle::kSolid,
                            Marker::kCircle, [&](const SessionProgress& x) { return rmse(x.hip); }));
  err.series.push_back(line("knee, " + mode_name(primary), okabe_ito::kVermillion, LineStyle::kSolid,
                            Marker::kSquare, [&](const SessionProgress& x) { return rmse(x.knee); }));
  err.series.push_back(line("hip, baseline", okabe_ito::kBlue, LineStyle::kDotted, Marker::kNone,
                            [&](const SessionProgress& x) { return rmse(x.baseline_hip); }));
  err.series.push_back(line("knee, baseline", okabe_ito::kVermillion, LineStyle::kDotted, Marker::kNone,
                            [&](const SessionProgress& x) { return rmse(x.baseline_knee); }));
  Panel cycles = panel("cycles per session", "cycles");
  cycles.series.push_back(line("arm cycles played whole", okabe_ito::kBluishGreen, LineStyle::kSolid,
                               Marker::kCircle,
                               [](const SessionProgress& x) { return double(x.played_cycles); }));
  cycles.series.push_back(line("cycles scored (Table II)", okabe_ito::kBluishGreen, LineStyle::kDashed,
                               Marker::kTriangle, [](const SessionProgress& x) { return double(x.cycles); }));
  auto counter = [](std::uint64_t SafetyCounts::*field) {
    return [field](const SessionProgress& x) {
      return x.safety ? static_cast<double>((*x.safety).*field) : kNaN;
    };
  };
  Panel stops = panel("protective stops per session", "stops");
  stops.series.push_back(line("protective stops latched", okabe_ito::kReddishPurple, LineStyle::kSolid,
                              Marker::kDiamond, counter(&SafetyCounts::stops)));
  Panel clamps = panel("clamped control periods per session", "control periods");
  clamps.series.push_back(line("clamped to the soft limits", okabe_ito::kOrange, LineStyle::kSolid,
                               Marker::kSquare, counter(&SafetyCounts::clamped_periods)));
  clamps.series.push_back(line("limited by the envelope's dynamics", okabe_ito::kSkyBlue, LineStyle::kDashed,
                               Marker::kTriangle, counter(&SafetyCounts::limited_periods)));
  for (Panel* p : {&stops, &clamps}) {
    bool any = false;
    for (const Series& s : p->series)
      for (double v : s.y) any = any || std::isfinite(v);
    if (!any) {  // no session recorded the actuator's safety topic: an empty frame that says so, not zeros
      Series frame;
      frame.line = LineStyle::kNone;
      add_point(frame, 1.0, 1.0);
      p->series = {frame};
      p->notes.push_back({1.0, 0.5, "n/a: no session recorded rt/rehab/actuator/safety", okabe_ito::kBlack});
    }
  }
  f.panels = {err, cycles, stops, clamps};
  // Headroom above the largest value, so that a point on it (a count of 1) is not drawn on the frame.
  for (Panel& p : f.panels) {
    double top = 0.0;
    for (const Series& s : p.series)
      for (double v : s.y)
        if (std::isfinite(v)) top = std::max(top, v);
    p.y.max = nice_ticks(0.0, top * 1.08 + 0.5).values.back();
  }
  return f;
}

}  // namespace rehab::report
