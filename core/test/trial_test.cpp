#include "rehab/core/trial.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

Trial make_trial(std::size_t n, double rate_hz) {
  Trial t;
  t.name = "unit.csv";
  t.rate_hz = rate_hz;
  for (std::size_t i = 0; i < n; ++i) {
    t.time_s.push_back(static_cast<double>(i) / rate_hz);
    for (auto& channel : t.angles_deg) channel.push_back(std::sin(0.1 * static_cast<double>(i)));
  }
  return t;
}

// Runs validate and returns the InputError message, or "" if it passed.
std::string validation_error(const Trial& t, std::size_t min_samples = 2) {
  try {
    validate(t, min_samples);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TrialSide, RoundTripsLongNames) {
  for (Side side : {Side::kRightArmLeftLeg, Side::kLeftArmRightLeg}) {
    EXPECT_EQ(parse_side(to_string(side)), side);
  }
  EXPECT_EQ(to_string(Side::kRightArmLeftLeg), "right-arm-left-leg");
  EXPECT_EQ(to_string(Side::kLeftArmRightLeg), "left-arm-right-leg");
}

TEST(TrialSide, ShortFormsNameTheArm) {
  EXPECT_EQ(parse_side("right"), Side::kRightArmLeftLeg);
  EXPECT_EQ(parse_side("left"), Side::kLeftArmRightLeg);
}

TEST(TrialSide, OppositeIsTheOtherPair) {
  EXPECT_EQ(opposite(Side::kRightArmLeftLeg), Side::kLeftArmRightLeg);
  EXPECT_EQ(opposite(Side::kLeftArmRightLeg), Side::kRightArmLeftLeg);
}

TEST(TrialSide, RejectsAnythingElse) {
  EXPECT_FALSE(parse_side(""));
  EXPECT_FALSE(parse_side("Right"));
  EXPECT_FALSE(parse_side("left-leg"));
  EXPECT_FALSE(parse_side("right-arm-left-leg "));
}

TEST(TrialValidate, AcceptsWellFormedTrial) {
  EXPECT_EQ(validation_error(make_trial(300, 100.0)), "");
  EXPECT_EQ(validation_error(make_trial(2, 30.0)), "");
}

TEST(TrialValidate, AcceptsGapsAsNaN) {
  Trial t = make_trial(10, 100.0);
  t.angle(Channel::kElbow)[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validation_error(t), "");
}

TEST(TrialValidate, ToleratesRoundingInTime) {
  Trial t = make_trial(1000, 120.0);
  // Times accumulated by repeated addition drift by a few ulps; that is not a non-uniform grid.
  double accumulated = 0.0;
  for (double& time : t.time_s) {
    time = accumulated;
    accumulated += 1.0 / 120.0;
  }
  EXPECT_EQ(validation_error(t), "");
}

TEST(TrialValidate, RejectsBadRate) {
  for (double rate :
       {0.0, -100.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    Trial t = make_trial(10, 100.0);
    t.rate_hz = rate;
    const std::string message = validation_error(t);
    EXPECT_NE(message.find("unit.csv: rate_hz"), std::string::npos) << message;
  }
}

TEST(TrialValidate, RejectsRaggedChannel) {
  Trial t = make_trial(10, 100.0);
  t.angle(Channel::kKnee).pop_back();
  const std::string message = validation_error(t);
  EXPECT_NE(message.find("channel 'knee' has 9 samples but time_s has 10"), std::string::npos) << message;
}

TEST(TrialValidate, RejectsTooFewSamples) {
  EXPECT_NE(validation_error(make_trial(1, 100.0)).find("at least 2"), std::string::npos);
  EXPECT_NE(validation_error(make_trial(0, 100.0)).find("time_s has 0 samples"), std::string::npos);
  EXPECT_NE(validation_error(make_trial(50, 100.0), 100).find("at least 100"), std::string::npos);
}

TEST(TrialValidate, RejectsTimeNotStartingAtZero) {
  Trial t = make_trial(10, 100.0);
  for (double& time : t.time_s) time += 1.0;
  EXPECT_NE(validation_error(t).find("time_s[0] = 1 must be 0"), std::string::npos) << validation_error(t);
}

TEST(TrialValidate, RejectsNonMonotonicTime) {
  Trial t = make_trial(10, 100.0);
  t.time_s[5] = t.time_s[4];
  EXPECT_NE(validation_error(t).find("time_s[5]"), std::string::npos);
  EXPECT_NE(validation_error(t).find("does not increase strictly"), std::string::npos);
}

TEST(TrialValidate, RejectsNonUniformTime) {
  Trial t = make_trial(10, 100.0);
  t.time_s[7] += 1e-5;  // a thousandth of a period: far beyond rounding
  const std::string message = validation_error(t);
  EXPECT_NE(message.find("time_s[7]"), std::string::npos) << message;
  EXPECT_NE(message.find("off the uniform grid"), std::string::npos) << message;
}

TEST(TrialValidate, RejectsNonFiniteTime) {
  Trial t = make_trial(10, 100.0);
  t.time_s[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validation_error(t).find("time_s[3]"), std::string::npos);
}

TEST(TrialValidate, RejectsInfiniteAngle) {
  Trial t = make_trial(10, 100.0);
  t.angle(Channel::kHip)[2] = -std::numeric_limits<double>::infinity();
  EXPECT_NE(validation_error(t).find("channel 'hip' sample 2 is infinite"), std::string::npos);
}

TEST(TrialValidate, RejectsNonFiniteEvents) {
  Trial t = make_trial(10, 100.0);
  t.foot_offs_s = {0.01, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_NE(validation_error(t).find("foot_offs_s[1]"), std::string::npos);
  t = make_trial(10, 100.0);
  t.foot_strikes_s = {std::numeric_limits<double>::infinity()};
  EXPECT_NE(validation_error(t).find("foot_strikes_s[0]"), std::string::npos);
}

TEST(TrialAccessors, DurationAndChannels) {
  Trial t = make_trial(301, 100.0);
  EXPECT_DOUBLE_EQ(t.duration_s(), 3.0);
  EXPECT_EQ(t.size(), 301u);
  t.angle(Channel::kShoulder)[0] = 42.0;
  EXPECT_EQ(t.angles_deg[0][0], 42.0);
  EXPECT_EQ(Trial{}.duration_s(), 0.0);
}

}  // namespace
}  // namespace rehab
