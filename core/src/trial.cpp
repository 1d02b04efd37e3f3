#include "rehab/core/trial.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "rehab/core/error.hpp"

namespace rehab {

namespace {

constexpr std::string_view kRightArmLeftLeg = "right-arm-left-leg";
constexpr std::string_view kLeftArmRightLeg = "left-arm-right-leg";

// Messages quote numbers with full precision: "time 0.0100000001 at sample 1" must show why it failed.
std::string format_number(double value) {
  std::ostringstream out;
  out.precision(std::numeric_limits<double>::max_digits10);
  out << value;
  return out.str();
}

void check_rate(const Trial& trial) {
  require(std::isfinite(trial.rate_hz) && trial.rate_hz > 0.0,
          message_prefix(trial) + "rate_hz must be a finite number > 0, got " + format_number(trial.rate_hz));
}

void check_length(const Trial& trial, std::size_t min_samples) {
  require(trial.size() >= min_samples, message_prefix(trial) + "time_s has " + std::to_string(trial.size()) +
                                           " samples, at least " + std::to_string(min_samples) +
                                           " are needed");
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const std::size_t length = trial.angles_deg[c].size();
    require(length == trial.size(), message_prefix(trial) + "channel '" + kChannelNames[c] + "' has " +
                                        std::to_string(length) + " samples but time_s has " +
                                        std::to_string(trial.size()));
  }
}

// Time must be i / rate_hz. The tolerance is a millionth of a period, plus a few ulps of the time
// itself so that times accumulated or printed in floating point (e.g. 0.1 + 0.2) still pass.
void check_time_grid(const Trial& trial) {
  const double period = 1.0 / trial.rate_hz;
  for (std::size_t i = 0; i < trial.size(); ++i) {
    const double t = trial.time_s[i];
    const double expected = static_cast<double>(i) * period;
    const double tolerance =
        1e-6 * period + 8.0 * std::numeric_limits<double>::epsilon() * std::abs(expected);
    const bool finite = std::isfinite(t);
    const bool increasing = i == 0 || t > trial.time_s[i - 1];
    if (finite && increasing && std::abs(t - expected) <= tolerance) continue;
    // The message is made only for the sample that fails: validation runs over every sample of every trial
    // of a calibration, and formatting numbers for each of them cost as much as the calibration's own work.
    const std::string where =
        message_prefix(trial) + "time_s[" + std::to_string(i) + "] = " + format_number(t);
    if (!finite) throw InputError(where + " is not a finite number");
    if (!increasing) throw InputError(where + " does not increase strictly");
    throw InputError(where + (i == 0 ? " must be 0 (time is trial-relative)"
                                     : " is off the uniform grid at " + format_number(trial.rate_hz) +
                                           " Hz (expected " + format_number(expected) + ")"));
  }
}

void check_values(const Trial& trial) {
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const std::vector<double>& values = trial.angles_deg[c];
    for (std::size_t i = 0; i < values.size(); ++i) {
      // NaN is a gap and allowed; only an infinity is a broken value.
      if (std::isinf(values[i]))
        throw InputError(message_prefix(trial) + "channel '" + kChannelNames[c] + "' sample " +
                         std::to_string(i) + " is infinite");
    }
  }
}

void check_events(const Trial& trial, const std::vector<double>& events, const char* field) {
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (!std::isfinite(events[i]))
      throw InputError(message_prefix(trial) + field + "[" + std::to_string(i) +
                       "] = " + format_number(events[i]) + " is not a finite number");
  }
}

}  // namespace

std::string_view to_string(Side side) {
  return side == Side::kRightArmLeftLeg ? kRightArmLeftLeg : kLeftArmRightLeg;
}

std::optional<Side> parse_side(std::string_view text) {
  // The short forms name the arm, because the arm is what the user straps the sensors to.
  if (text == kRightArmLeftLeg || text == "right") return Side::kRightArmLeftLeg;
  if (text == kLeftArmRightLeg || text == "left") return Side::kLeftArmRightLeg;
  return std::nullopt;
}

Side opposite(Side side) {
  return side == Side::kRightArmLeftLeg ? Side::kLeftArmRightLeg : Side::kRightArmLeftLeg;
}

void validate(const Trial& trial, std::size_t min_samples) {
  check_rate(trial);
  check_length(trial, min_samples);
  check_time_grid(trial);
  check_values(trial);
  check_events(trial, trial.foot_strikes_s, "foot_strikes_s");
  check_events(trial, trial.foot_offs_s, "foot_offs_s");
  require(std::isfinite(trial.start_time_s),
          message_prefix(trial) + "start_time_s = " + format_number(trial.start_time_s) + " is not finite");
}

std::string message_prefix(const Trial& trial) {
  return (trial.name.empty() ? "unnamed trial" : trial.name) + ": ";
}

}  // namespace rehab
