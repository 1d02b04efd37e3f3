// The online mapper: arm samples in, one at a time; leg setpoints out, one per arm sample.
// The one class behind both `rehab evaluate` (offline, from files) and the DDS mapper component.
//
//   rehab::OnlineMapper mapper(model, rehab::MapperMode::kPaper);
//   for (const auto& s : arm_stream) {
//     rehab::MapperStep step = mapper.push(s);
//     if (step.setpoint.valid) send(step.setpoint);        // 100 Hz leg setpoints
//     if (step.mapped) publish(*step.mapped);              // a restored cycle, once per arm cycle
//   }
//
// Timing (the paper's): the features of arm cycle i are known when it closes, at t_end(i); the restored
// curve then plays from t_end(i) until the next accepted cycle closes, wrapping periodically if the arm
// cycle outlasts it. A rejected cycle changes nothing: the current curve keeps playing. Before the first
// accepted cycle there is no setpoint (valid = false) and an actuator holds. When no cycle has closed for
// segmentation.max_cycle_s (the arm is held still, or its pattern is not a gait any more) the mapper stops
// playing: valid = false again, status kHoldNoArmCycle, until the next accepted cycle.
// In whole-cycle-phase mode the curve is indexed by a continuous estimate of the arm's phase (ArmPhaseLock,
// phase 0 = the boundary the segmenter closes the cycle on) instead of (t - start) / period; it never plays
// backwards, moves by a bounded step, holds at phase 1 if the arm's cycle outlasts its estimate, and
// resyncs at every boundary.
// With amplitude.adapt_cycles = N > 0 the arm curves and features of every accepted cycle are scaled about
// their mean by a per-channel factor learned from the session's first N accepted cycles (calibration mean
// amplitude / session mean amplitude, bounded); the first N - 1 cycles are mapped unscaled.
// push() never throws; it allocates only when a cycle closes (the restored curve), never per sample.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "rehab/core/cycles.hpp"
#include "rehab/core/model.hpp"
#include "rehab/core/phase_estimator.hpp"
#include "rehab/core/restoration.hpp"

namespace rehab {

struct ArmSample {
  double t = 0.0;  // seconds, increasing
  double shoulder_deg = 0.0;
  double elbow_deg = 0.0;
};

enum class MapperStatus {
  kWarmup,          // no accepted cycle yet
  kPlaying,         // playing the latest restoration
  kHoldNoArmCycle,  // no arm cycle for max_cycle_s: hold, do not keep walking the leg
};
std::string_view to_string(MapperStatus status);

struct LegSetpoint {
  MapperStatus status = MapperStatus::kWarmup;
  double t = 0.0;
  double hip_deg = 0.0;
  double knee_deg = 0.0;
  bool valid = false;
  long source_cycle = -1;  // id of the arm cycle whose restoration this is
  double phase = 0.0;      // (t - start) / period, before wrapping; whole-cycle-phase: the arm's phase
};

struct MappedCycle {
  long id = 0;  // counts closed cycles from 0, accepted or not
  CycleSpan span;
  Extremes arm;
  RestoredCycle restored;
  double start_t = 0.0;  // when its curve starts playing (= span.t_end)
};

struct MapperStep {
  LegSetpoint setpoint;
  std::optional<CycleSpan> closed;    // a cycle closed at this sample (accepted or rejected)
  std::optional<MappedCycle> mapped;  // ... and its restoration, when accepted
};

// The phase lock as the mapper starts it: normalised by the calibration's mean shoulder trough, peak and
// cycle duration until the first accepted cycle closes.
ArmPhaseLock make_phase_lock(const Model& model);

class OnlineMapper final {
 public:
  OnlineMapper(std::shared_ptr<const Model> model, MapperMode mode);

  MapperStep push(const ArmSample& sample);
  void reset();

  MapperMode mode() const { return mode_; }
  const std::array<int, kCycleRejectCount>& rejected() const { return rejected_; }
  int accepted() const { return accepted_; }
  // Accepted cycles whose arm pattern lay outside calibration: played as the baseline curve instead.
  int out_of_calibration() const { return out_of_calibration_; }
  // Per-channel arm scale in use (shoulder, elbow); 1 until amplitude adaptation has learned it.
  const std::array<double, 2>& arm_scale() const { return arm_scale_; }

 private:
  LegSetpoint setpoint_at(double t) const;
  void adapt_amplitude(ArmCycle& arm, Eigen::Vector4d& features);

  std::shared_ptr<const Model> model_;
  MapperMode mode_;
  RateGate shoulder_gate_;
  RateGate elbow_gate_;
  CycleSegmenter segmenter_;
  // Ring buffer of the last capacity_ samples, indexed by push count: a closed cycle is copied out of it.
  std::size_t capacity_ = 0;
  std::size_t pushed_ = 0;
  std::vector<double> shoulder_, elbow_;
  std::vector<unsigned char> shoulder_ok_, elbow_ok_;
  std::vector<double> scratch_sh_, scratch_el_;
  std::vector<unsigned char> scratch_sh_ok_, scratch_el_ok_;
  std::optional<MappedCycle> playing_;
  long next_cycle_id_ = 0;
  std::array<int, kCycleRejectCount> rejected_{};
  int accepted_ = 0;
  int out_of_calibration_ = 0;
  ArmPhaseLock phase_lock_;
  std::array<double, 2> calibration_amplitude_{};  // mean shoulder / elbow peak - trough in calibration
  std::array<double, 2> session_amplitude_sum_{};
  int amplitude_cycles_ = 0;
  std::array<double, 2> arm_scale_{1.0, 1.0};
};

}  // namespace rehab
