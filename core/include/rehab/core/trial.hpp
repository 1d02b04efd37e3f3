// One recorded walking trial reduced to the four sagittal angles the method uses.
//
//   rehab::Trial t = rehab::io::load_trial("data/btkdata-pig/PiG_Motion-FlatFoot-Full.c3d", {});
//   double shoulder_at_1s = t.angle(rehab::Channel::kShoulder)[100];   // degrees, flexion positive
//
// The arm is the driving (healthy) arm and the leg the driven (injured) one; which side is which is `side`.
// All angles are flexion-positive degrees; a missing sample (a mocap gap) is NaN and is never invented.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rehab {

// Which arm drives which leg. The paper: right arm drives the left leg.
enum class Side { kRightArmLeftLeg, kLeftArmRightLeg };

std::string_view to_string(Side side);                  // "right-arm-left-leg" / "left-arm-right-leg"
std::optional<Side> parse_side(std::string_view text);  // accepts the above and "right"/"left" (the arm)
// The other pair: the patient's other arm and healthy leg, which a mirrored (self) calibration learns from.
Side opposite(Side side);

// The four channels, in this order everywhere (arrays, CSV columns, model rows).
enum class Channel : std::size_t { kShoulder = 0, kElbow = 1, kHip = 2, kKnee = 3 };
inline constexpr std::size_t kChannelCount = 4;
inline constexpr std::array<const char*, kChannelCount> kChannelNames = {"shoulder", "elbow", "hip", "knee"};

struct Trial {
  std::string name;           // path or label, used in every message about this trial
  std::string source_format;  // "c3d", "bvh", "amc", "csv"
  Side side = Side::kRightArmLeftLeg;
  double rate_hz = 0.0;        // uniform sample rate of time_s
  double start_time_s = 0.0;   // time of the first sample in the original recording
  std::vector<double> time_s;  // trial-relative, starts at 0, uniform at rate_hz
  std::array<std::vector<double>, kChannelCount> angles_deg;  // NaN marks a missing sample
  std::vector<double> foot_strikes_s;  // driven-leg foot strikes, trial-relative seconds (may be empty)
  std::vector<double> foot_offs_s;     // driven-leg foot offs, trial-relative seconds (may be empty)

  std::size_t size() const { return time_s.size(); }
  const std::vector<double>& angle(Channel c) const { return angles_deg[static_cast<std::size_t>(c)]; }
  std::vector<double>& angle(Channel c) { return angles_deg[static_cast<std::size_t>(c)]; }
  double duration_s() const { return time_s.empty() ? 0.0 : time_s.back() - time_s.front(); }
};

// Throws InputError naming the trial and the field when the trial breaks an invariant above
// (non-uniform or non-monotonic time, ragged channels, non-positive rate, infinite values, too few samples).
void validate(const Trial& trial, std::size_t min_samples = 2);

// "NAME: " (its file path when loaded; "unnamed trial: " without one): how every message about a trial
// starts, so that a CLI error points at the file.
std::string message_prefix(const Trial& trial);

}  // namespace rehab
