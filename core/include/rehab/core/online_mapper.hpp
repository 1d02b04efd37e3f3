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
// In whole-cycle-phase mode (and whole-cycle, when calibration chose it: plays_by_phase) the curve is
// indexed by a continuous estimate of the arm's phase (ArmPhaseLock, phase 0 = the boundary the segmenter
// closes the cycle on) instead of (t - start) / period; it never plays backwards, advances at a bounded rate
// that changes smoothly, holds at phase 1 if the arm's cycle outlasts its estimate, and resyncs at every
// boundary.
// With amplitude.adapt_cycles = N > 0 the arm curves and features of every accepted cycle are scaled about
// their mean by a per-channel factor learned from the session's first N accepted cycles (calibration mean
// amplitude / session mean amplitude, bounded); the first N - 1 cycles are mapped unscaled. With
// amplitude.adapt_offset = 1 they are also shifted by the calibration mean mid-range minus the session's
// (the patient's own arm offset, from the same first N cycles).
// Hand-overs (blend.hand_over_s = tau > 0, docs/METHOD.md §10): where the played curve changes the output is
// blended from the old one continued into the new one over tau, so value and slope stay continuous:
//   next restored cycle: from the previous curve itself, played on past its hand-over at its own pace;
//   resume after a hold (or after any invalid setpoint): from the last value emitted, at zero slope (the
//     actuator held it);
//   a seeded mapper (seed(): a model swap, the old mapper's last_output()): from that value and slope,
//     carried on; at zero slope once a setpoint was invalid in between (the new mapper warms up: the
//     actuator held);
//   whole-cycle-phase, a rejected cycle closing: the arm's phase resyncs, so the played phase jumps on the
//     same curve: from that curve played on at its own pace;
//   a blend still running when the next one starts: from the output's last value and slope, carried on.
// The very first accepted cycle of an unseeded mapper starts from nothing: the actuator's soft start (ramp-in
// from the measured posture) joins it.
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

// Whether `mode` plays its curve at the arm's estimated phase (whole-cycle-phase; whole-cycle when
// calibration chose it, Model::whole_cycle_play) rather than by the clock.
bool plays_by_phase(const Model& model, MapperMode mode);

// The phase lock as the mapper starts it: normalised by the calibration's mean shoulder trough, peak and
// cycle duration until the first accepted cycle closes.
ArmPhaseLock make_phase_lock(const Model& model);

// The output as the actuator last received it: value and slope (the backward difference of the last two
// valid setpoints; 0 when the one before was not valid).
struct LegOutput {
  double t = 0.0;
  double hip_deg = 0.0;
  double knee_deg = 0.0;
  double hip_deg_s = 0.0;
  double knee_deg_s = 0.0;
};

class OnlineMapper final {
 public:
  OnlineMapper(std::shared_ptr<const Model> model, MapperMode mode);

  MapperStep push(const ArmSample& sample);
  // Starts over as if just built (no seed, no last output).
  void reset();
  // Start from the output of the mapper this one replaces: its first curve blends from there.
  void seed(const LegOutput& previous);
  // The last valid setpoint emitted (after seed(): the seed until a setpoint is emitted).
  const std::optional<LegOutput>& last_output() const { return last_; }

  MapperMode mode() const { return mode_; }
  const std::array<int, kCycleRejectCount>& rejected() const { return rejected_; }
  int accepted() const { return accepted_; }
  // Accepted cycles whose arm pattern lay outside calibration: played as the baseline curve instead.
  int out_of_calibration() const { return out_of_calibration_; }
  // Per-channel arm scale in use (shoulder, elbow); 1 until amplitude adaptation has learned it.
  const std::array<double, 2>& arm_scale() const { return arm_scale_; }
  // Per-channel arm shift in use, degrees (shoulder, elbow); 0 unless amplitude.adapt_offset has learned it.
  const std::array<double, 2>& arm_shift() const { return arm_shift_; }

 private:
  enum class HandOverFrom { kNone, kCurve, kCarried };
  struct HandOver {
    HandOverFrom from = HandOverFrom::kNone;
    double t0 = 0.0;
    LegOutput carried;                   // kCarried: this value and slope carried on
    const MappedCycle* curve = nullptr;  // kCurve: previous_, or playing_ itself when only its phase jumps
    double curve_phase = 0.0;            // kCurve: the curve's phase at curve_t, advancing at 1 / its period
    double curve_t = 0.0;
  };

  LegSetpoint setpoint_at(double t) const;
  // The setpoint blended with the hand-over in progress (or the one it starts), recorded as the last output.
  // `new_curve`: the curve (or, whole-cycle-phase, its phase) changed at this sample; old_curve: what played.
  LegSetpoint continued(LegSetpoint sp, const MappedCycle* old_curve, bool new_curve);
  void start_hand_over(double t, bool new_curve, const MappedCycle* old_curve);
  void old_side(double t, double& hip, double& knee) const;  // the hand-over's old curve continued, at t
  void adapt_amplitude(ArmCycle& arm, Eigen::Vector4d& features);

  std::shared_ptr<const Model> model_;
  MapperMode mode_;
  bool by_phase_;  // plays_by_phase(model, mode)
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
  std::optional<MappedCycle> previous_;  // the curve playing_ replaced: the old side of a hand-over
  HandOver hand_over_;
  std::optional<LegOutput> last_;
  double last_phase_ = 0.0;
  bool last_valid_ = false;  // the previous push emitted a valid setpoint (or a seed stands for one)
  long next_cycle_id_ = 0;
  std::array<int, kCycleRejectCount> rejected_{};
  int accepted_ = 0;
  int out_of_calibration_ = 0;
  ArmPhaseLock phase_lock_;
  std::array<double, 2> calibration_amplitude_{};  // mean shoulder / elbow peak - trough in calibration
  std::array<double, 2> calibration_mid_{};        // mean shoulder / elbow (peak + trough) / 2 in calibration
  std::array<double, 2> session_amplitude_sum_{};
  std::array<double, 2> session_mid_sum_{};
  int amplitude_cycles_ = 0;
  std::array<double, 2> arm_scale_{1.0, 1.0};
  std::array<double, 2> arm_shift_{0.0, 0.0};
};

}  // namespace rehab
