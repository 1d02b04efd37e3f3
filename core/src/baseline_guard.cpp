#include "rehab/core/baseline_guard.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>

#include "rehab/core/error.hpp"
#include "rehab/core/folds.hpp"
#include "rehab/core/neighbour_index.hpp"

namespace rehab {

double BaselineGuard::weight(double ratio) const {
  const double ramp = span > 0.0 ? std::max(0.0, ratio - start) / span : 0.0;
  return std::clamp(floor + ramp, 0.0, 1.0);
}

namespace {

// The standardised arm shape: the inputs without the last, the duration (pace is allowed to change).
Eigen::VectorXd shape_z(const WholeCycleMap& map, const Eigen::VectorXd& inputs) {
  const Eigen::Index shape = inputs.size() - 1;
  return (inputs.head(shape) - map.input_mean.head(shape)).cwiseQuotient(map.input_scale.head(shape));
}

}  // namespace

double guard_distance(const WholeCycleMap& map, const Eigen::VectorXd& inputs, GuardDistance measure) {
  if (measure == GuardDistance::kFromCentre) {
    // distance_limit is 1.5 x the largest calibration distance (fit_whole_cycle).
    const double largest = map.distance_limit / 1.5;
    return largest > 0.0 ? map.distance(inputs) / largest : 0.0;
  }
  if (!map.has_neighbours()) return 0.0;
  const Eigen::Index shape = inputs.size() - 1;
  const Eigen::VectorXd z = shape_z(map, inputs);
  const double nearest =
      (map.calibration_z.leftCols(shape).rowwise() - z.transpose()).rowwise().squaredNorm().minCoeff();
  return std::sqrt(nearest / static_cast<double>(shape));
}

double guard_weight(const BaselineGuard& guard, const WholeCycleMap& map, const Eigen::VectorXd& inputs) {
  return guard.off() ? 0.0 : guard.weight(guard_distance(map, inputs, guard.distance));
}

BaselineGuard choose_baseline_guard(const std::vector<GuardSample>& samples) {
  const auto sse = [&](const BaselineGuard& g) {
    double s = 0.0;
    for (const GuardSample& x : samples) {
      const double w = g.weight(g.distance == GuardDistance::kFromCentre ? x.from_centre : x.from_nearest);
      s += x.weight * (x.aa - 2.0 * w * x.ad + w * w * x.dd);
    }
    return s;
  };
  // Least shrink first, so that ties keep it: the floor ascending, no ramp before any, a ramp that starts
  // later and rises slower before one that starts sooner and rises faster.
  BaselineGuard best;
  double best_sse = sse(best);
  const double off_sse = best_sse;
  for (int f = 0; f <= 10; ++f) {
    for (GuardDistance measure : {GuardDistance::kFromCentre, GuardDistance::kFromNearest}) {
      for (double start : {-1.0, 3.0, 2.0, 1.5, 1.25, 1.0, 0.75, 0.5, 0.25}) {
        for (double span : {4.0, 2.0, 1.0, 0.5, 0.25}) {
          BaselineGuard g;
          g.floor = f / 10.0;
          g.distance = start < 0.0 ? GuardDistance::kFromCentre : measure;
          g.start = start < 0.0 ? 0.0 : start;
          g.span = start < 0.0 ? 0.0 : span;
          const double s = sse(g);
          if (s < best_sse) {
            best = g;
            best_sse = s;
          }
          if (start < 0.0) break;  // one candidate without a ramp
        }
      }
    }
  }
  double cycles = 0.0;
  for (const GuardSample& x : samples) cycles += x.weight;
  const double n = std::max(1.0, cycles);
  best.cv_rmse_deg = std::sqrt(std::max(0.0, best_sse) / n);
  best.cv_rmse_off_deg = std::sqrt(std::max(0.0, off_sse) / n);
  return best;
}

namespace {

// a0 counts fully, each cos/sin term by half (Parseval), averaged over the two joints' series.
Eigen::VectorXd curve_weights(Eigen::Index outputs) {
  Eigen::VectorXd w = Eigen::VectorXd::Constant(outputs, 0.25);
  w[0] = 0.5;
  if (outputs / 2 > 0) w[outputs / 2] = 0.5;
  return w;
}

}  // namespace

std::vector<GuardSample> guard_samples(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                                       const std::vector<int>& trial_of_row, const std::vector<int>& fold_of,
                                       const GuardFit& fit, const std::optional<WholeCycleChoice>& given) {
  const Eigen::Index m = inputs.rows();
  require(targets.rows() == m && static_cast<Eigen::Index>(fold_of.size()) == m &&
              static_cast<Eigen::Index>(trial_of_row.size()) == m,
          "baseline guard: inputs, targets, trials and folds must have one row per cycle");
  const bool large = m > kGuardLargeCalibration;
  std::optional<WholeCycleChoice> choice = given;
  if (large && !choice)
    choice = choice_of(
        fit_whole_cycle(inputs, targets, trial_of_row, fit.folds, fit.arm_order, fit.max_neighbours));
  const long stride_all = (m + kGuardMaxScoredPerPartition - 1) / kGuardMaxScoredPerPartition;
  const Eigen::VectorXd w = curve_weights(targets.cols());
  const Eigen::Index shape = inputs.cols() - 1;  // guard_distance leaves the duration out
  std::map<int, std::vector<Eigen::Index>> held_out_of;
  for (Eigen::Index i = 0; i < m; ++i) held_out_of[fold_of[static_cast<std::size_t>(i)]].push_back(i);
  std::vector<GuardSample> samples;
  for (const auto& [fold, held_out] : held_out_of) {
    const auto train_rows = m - static_cast<Eigen::Index>(held_out.size());
    if (train_rows < 4) continue;
    Eigen::MatrixXd x(train_rows, inputs.cols()), y(train_rows, targets.cols());
    std::vector<int> trials;
    for (Eigen::Index i = 0, r = 0; i < m; ++i) {
      if (fold_of[static_cast<std::size_t>(i)] == fold) continue;
      x.row(r) = inputs.row(i);
      y.row(r++) = targets.row(i);
      trials.push_back(trial_of_row[static_cast<std::size_t>(i)]);
    }
    // Small: refitted with its own cross-validation on the training rows only, so the guard sees the error
    // of the hyper-parameters' choice too, which on a small calibration is much of the error. Large: the
    // whole map's choice, and an even sample of the held-out cycles (kGuardLargeCalibration).
    const WholeCycleMap map =
        large ? fit_whole_cycle_at(x, y, fit.arm_order, *choice)
              : fit_whole_cycle(x, y, trials, fit.folds, fit.arm_order, fit.max_neighbours);
    const auto stride = static_cast<std::size_t>(large ? stride_all : 1);
    const double weight =
        static_cast<double>(held_out.size()) / static_cast<double>((held_out.size() + stride - 1) / stride);
    // The nearest calibration shape through a tree of the training cycles' shapes: guard_distance's scan,
    // one tree search per held-out cycle instead of a pass over every training cycle.
    const std::optional<NeighbourIndex> shapes =
        map.has_neighbours() ? std::optional<NeighbourIndex>(map.calibration_z.leftCols(shape))
                             : std::nullopt;
    std::vector<Neighbour> nearest;
    for (std::size_t j = 0; j < held_out.size(); j += stride) {
      const Eigen::Index i = held_out[j];
      const Eigen::VectorXd u = inputs.row(i).transpose();
      Eigen::VectorXd played;
      if (!map.unusual(u))
        played = map.predict(u);
      else
        played =
            fit.neighbour_fallback && map.has_neighbours() ? map.neighbour_prediction(u) : map.output_mean;
      const Eigen::VectorXd a = targets.row(i).transpose() - played;
      const Eigen::VectorXd d = map.output_mean - played;
      double from_nearest = 0.0;
      if (shapes) {
        shapes->nearest(shape_z(map, u), 1, nearest);
        from_nearest = std::sqrt(nearest.front().d2 / static_cast<double>(shape));
      }
      samples.push_back(GuardSample{guard_distance(map, u, GuardDistance::kFromCentre), from_nearest,
                                    a.cwiseProduct(a).dot(w), a.cwiseProduct(d).dot(w),
                                    d.cwiseProduct(d).dot(w), weight});
    }
  }
  return samples;
}

BaselineGuard fit_baseline_guard(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                                 const std::vector<int>& trial_of_row, const std::vector<int>& walker_of_row,
                                 const GuardFit& fit, const std::vector<int>& source_of_row,
                                 const std::optional<WholeCycleChoice>& given) {
  const auto m = static_cast<std::size_t>(inputs.rows());
  const int folds = fit.folds;
  require(trial_of_row.size() == m && walker_of_row.size() == m && folds >= 2,
          "baseline guard: need a trial and a walker per cycle, and at least 2 folds");
  require(source_of_row.empty() || source_of_row.size() == m,
          "baseline guard: need a source per cycle (or none at all)");
  const auto distinct = [](const std::vector<int>& keys) {
    std::map<int, int> seen;
    for (int k : keys) seen.emplace(k, 0);
    return seen.size();
  };
  const bool by_source = distinct(source_of_row) >= 2;
  // With one walker the cross-validation cannot hold out a new one: what it would choose is how much a
  // small calibration's map varies between its own trials, not how far it carries to another walker.
  if (distinct(walker_of_row) < 2 && !by_source) return BaselineGuard{};
  const bool large = static_cast<long>(m) > kGuardLargeCalibration;
  std::optional<WholeCycleChoice> choice = given;
  if (large && !choice)  // once for the three partitions
    choice =
        choice_of(fit_whole_cycle(inputs, targets, trial_of_row, folds, fit.arm_order, fit.max_neighbours));
  // By trial, as fit_whole_cycle folds them (by cycle when there are fewer trials than folds).
  const std::vector<int> fold_of = group_folds(trial_of_row, folds);
  const auto kind = [&](const std::vector<int>& keys) {
    return large ? round_robin_folds(keys, kGuardMaxFoldsPerKind) : keys;
  };
  std::vector<GuardSample> samples = guard_samples(inputs, targets, trial_of_row, fold_of, fit, choice);
  const std::vector<GuardSample> more =
      guard_samples(inputs, targets, trial_of_row, kind(walker_of_row), fit, choice);
  samples.insert(samples.end(), more.begin(), more.end());
  if (by_source) {
    const std::vector<GuardSample> new_lab =
        guard_samples(inputs, targets, trial_of_row, kind(source_of_row), fit, choice);
    samples.insert(samples.end(), new_lab.begin(), new_lab.end());
  }
  return choose_baseline_guard(samples);
}

std::string walker_key(const std::string& trial_name) {
  std::string name = trial_name.substr(trial_name.find_last_of("/\\") + 1);
  const auto dot = name.find_last_of('.');
  if (dot != std::string::npos && dot > 0) name.erase(dot);
  const auto last_digit = name.find_last_of("0123456789");
  if (last_digit == std::string::npos) return name;
  std::size_t first = last_digit;
  while (first > 0 && std::isdigit(static_cast<unsigned char>(name[first - 1]))) --first;
  return first > 0 ? name.substr(0, first) : name;
}

}  // namespace rehab
