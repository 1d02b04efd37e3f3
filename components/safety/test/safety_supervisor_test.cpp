// The safety state machine, transition by transition (docs/SAFETY.md lists each with its test).
#include "rehab/safety/safety_supervisor.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rehab/core/error.hpp"
#include "test_limits.hpp"

namespace rehab::safety {
namespace {

using Motion = Decision::Motion;
constexpr double kH = 0.01;

using test::test_limits;

// A supervisor and an envelope stepped together, as the actuator bridge does each control period.
struct Rig {
  SafetySupervisor sup{SupervisorConfig{0.03, 0.5, 5}};
  MotionEnvelope env{test_limits(), kH};
  double now = 100.0;
  Rig() { EXPECT_TRUE(env.reset({0.0, 0.0})); }
  Decision period() {
    const Decision d = sup.decide(now, env.state());
    if (d.motion == Motion::kTrack) env.track(d.target);
    if (d.motion == Motion::kBrake) env.brake();
    sup.after_step(env);
    now += kH;
    return d;
  }
  // One period with a fresh setpoint message first.
  Decision period_with(const JointVector& sp) {
    sup.on_setpoint(now, SetpointKind::kValid, sp);
    return period();
  }
  void run_until(SafetyState s, int max_periods, const JointVector& sp, bool send = true) {
    for (int k = 0; k < max_periods && sup.state() != s; ++k) send ? period_with(sp) : period();
    ASSERT_EQ(sup.state(), s);
  }
};

TEST(SafetySupervisor, StartsInactiveAndCommandsNothing) {
  Rig r;
  EXPECT_EQ(r.sup.state(), SafetyState::kInactive);
  EXPECT_EQ(r.period().motion, Motion::kNone);
  r.sup.on_setpoint(r.now, SetpointKind::kValid, {10.0, 10.0});  // ignored while inactive
  EXPECT_EQ(r.sup.state(), SafetyState::kInactive);
}

TEST(SafetySupervisor, ActivateHoldsUntilTheFirstSetpointWithoutArmingTheDeadline) {
  Rig r;
  r.sup.activate(r.now);
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(r.period().motion, Motion::kBrake);
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding) << "no setpoint yet is no stop";
  // Empty setpoints (the mapper warming up) with gaps between them do not arm it either.
  r.sup.on_setpoint(r.now, SetpointKind::kEmpty, {});
  for (int k = 0; k < 10; ++k) r.period();
  EXPECT_FALSE(r.sup.latched());
  // The first valid one does; from then on an empty one must come in time too.
  r.period_with({1.0, 1.0});
  r.sup.on_setpoint(r.now, SetpointKind::kEmpty, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  for (int k = 0; k < 5; ++k) r.period();
  EXPECT_EQ(r.sup.cause(), StopCause::kSetpointDeadline);
}

TEST(SafetySupervisor, HoldingToRampingInToTrackingIsASoftStartFromThePosture) {
  Rig r;
  r.sup.activate(r.now);
  r.period_with({40.0, 60.0});
  EXPECT_EQ(r.sup.state(), SafetyState::kRampingIn);
  EXPECT_NEAR(r.env.state()[kHip].position_deg, 0.0, 1e-3) << "the ramp starts where the joint is";
  double last = 0.0;
  for (int k = 0; k < 49; ++k) {
    r.period_with({40.0, 60.0});
    const double p = r.env.state()[kHip].position_deg;
    EXPECT_GE(p, last - 1e-12);
    last = p;
  }
  EXPECT_GT(last, 30.0);
  r.period_with({40.0, 60.0});
  EXPECT_EQ(r.sup.state(), SafetyState::kTracking);
  r.period_with({40.0, 60.0});
  EXPECT_NEAR(r.env.state()[kHip].position_deg, 40.0, 1e-9);
}

TEST(SafetySupervisor, AnEmptySetpointHoldsAndTheNextOneRampsInAgain) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {10.0, 10.0});
  r.sup.on_setpoint(r.now, SetpointKind::kEmpty, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  EXPECT_EQ(r.period().motion, Motion::kBrake);
  r.period_with({20.0, 20.0});
  EXPECT_EQ(r.sup.state(), SafetyState::kRampingIn);
}

// follow() is the setpoint playout's target (setpoint_playout.hpp): it steers ramping-in and tracking, and
// is no setpoint message: it neither starts a motion nor keeps the deadline from expiring.
TEST(SafetySupervisor, FollowSteersRampingInAndTrackingOnlyAndIsNoSetpointMessage) {
  Rig r;
  r.sup.activate(r.now);
  r.sup.follow({5.0, 5.0});
  EXPECT_EQ(r.period().motion, Motion::kBrake) << "holding: a played target starts nothing";
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  r.period_with({10.0, 20.0});
  ASSERT_EQ(r.sup.state(), SafetyState::kRampingIn);
  r.sup.follow({0.0, 0.0});  // the ramp blends toward the played target, not toward the message's
  EXPECT_NEAR(r.period().target[kKnee], 0.0, 1e-12);
  r.run_until(SafetyState::kTracking, 100, {10.0, 20.0});
  r.sup.follow({3.0, 4.0});
  Decision d = r.period();
  EXPECT_EQ(d.motion, Motion::kTrack);
  EXPECT_EQ(d.target, (JointVector{3.0, 4.0}));
  r.sup.follow({std::nan(""), 4.0});
  EXPECT_EQ(r.period().target, (JointVector{3.0, 4.0})) << "a non-finite target is never taken";
  for (int k = 0; k < 4; ++k) {
    r.sup.follow({3.0, 4.0});
    r.period();
  }
  EXPECT_EQ(r.sup.cause(), StopCause::kSetpointDeadline) << "played targets do not feed the deadline";
  r.sup.follow({9.0, 9.0});
  EXPECT_EQ(r.period().motion, Motion::kBrake);
}

TEST(SafetySupervisor, AMissedDeadlineLatchesAStopThatBrakesToStandstill) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {10.0, 10.0});
  const double last = r.now - kH;  // the last setpoint came with the last period
  for (int k = 0; k < 10 && !r.sup.latched(); ++k) r.period();
  ASSERT_TRUE(r.sup.latched());
  EXPECT_EQ(r.sup.cause(), StopCause::kSetpointDeadline);
  EXPECT_GE(r.now - kH - last, 0.03);
  EXPECT_LE(r.sup.last_deadline_stop_latency_s(), kH + 1e-9) << "noticed at the first period after it";
  r.run_until(SafetyState::kStopped, 100, {}, false);
  EXPECT_TRUE(r.env.at_rest());
  EXPECT_EQ(r.sup.stops(), 1u);
}

TEST(SafetySupervisor, NothingUpstreamReleasesALatchedStop) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {10.0, 10.0});
  r.run_until(SafetyState::kStopped, 100, {}, false);
  const double p = r.env.state()[kHip].position_deg;
  for (int k = 0; k < 100; ++k) EXPECT_EQ(r.period_with({50.0, 50.0}).motion, Motion::kBrake);
  EXPECT_EQ(r.sup.state(), SafetyState::kStopped);
  EXPECT_EQ(r.env.state()[kHip].position_deg, p) << "no motion after the stop";
  // Not even a lifecycle cycle.
  r.sup.deactivate();
  r.period();
  EXPECT_EQ(r.sup.state(), SafetyState::kInactive);
  r.sup.activate(r.now);
  r.period_with({50.0, 50.0});
  EXPECT_TRUE(r.sup.latched());
  EXPECT_NE(r.sup.state(), SafetyState::kTracking);
}

TEST(SafetySupervisor, RearmIsRefusedWhileTheDeadlineIsStillMissedThenSoftStarts) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {10.0, 10.0});
  r.run_until(SafetyState::kStopped, 100, {}, false);
  for (int k = 0; k < 10; ++k) r.period();
  const RearmOutcome refused = r.sup.rearm(r.now);
  EXPECT_FALSE(refused.accepted);
  EXPECT_NE(refused.reason.find("setpoints still missing"), std::string::npos);
  EXPECT_EQ(r.sup.state(), SafetyState::kStopped);
  // The mapper is back: setpoints flow, and are not followed before the re-arm.
  r.period_with({30.0, 30.0});
  EXPECT_EQ(r.sup.state(), SafetyState::kStopped);
  EXPECT_TRUE(r.sup.rearm(r.now).accepted);
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  EXPECT_FALSE(r.sup.latched());
  const double from = r.env.state()[kHip].position_deg;
  r.period_with({30.0, 30.0});
  EXPECT_EQ(r.sup.state(), SafetyState::kRampingIn);
  EXPECT_NEAR(r.env.state()[kHip].position_deg, from, 0.01) << "a soft start, not a jump";
}

TEST(SafetySupervisor, RearmWhileStillStoppingIsRefused) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {40.0, 40.0});
  for (int k = 0; k < 3; ++k) r.period_with({-20.0, 70.0});  // moving fast
  r.sup.estop("test");
  EXPECT_EQ(r.sup.state(), SafetyState::kStopping);
  EXPECT_FALSE(r.sup.rearm(r.now).accepted);
}

TEST(SafetySupervisor, EStopLatchesInEveryStateAndOnlyRearmReleasesIt) {
  for (const SafetyState before :
       {SafetyState::kInactive, SafetyState::kHolding, SafetyState::kRampingIn, SafetyState::kTracking}) {
    Rig r;
    if (before != SafetyState::kInactive) {
      r.sup.activate(r.now);
      if (before != SafetyState::kHolding) r.run_until(before, 100, {5.0, 5.0});
    }
    r.sup.estop("operator");
    EXPECT_TRUE(r.sup.estop_latched()) << to_string(before);
    EXPECT_EQ(r.sup.cause(), StopCause::kEStop);
    if (before == SafetyState::kInactive) {
      EXPECT_EQ(r.sup.state(), SafetyState::kInactive);
      r.sup.activate(r.now);
    }
    r.run_until(SafetyState::kStopped, 100, {5.0, 5.0});
    EXPECT_TRUE(r.sup.rearm(r.now).accepted);
    EXPECT_FALSE(r.sup.estop_latched());
    EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  }
}

TEST(SafetySupervisor, MalformedSetpointLatchesABadSetpointStop) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {5.0, 5.0});
  r.sup.on_setpoint(r.now, SetpointKind::kMalformed, {}, "position 0 is NaN");
  EXPECT_EQ(r.sup.state(), SafetyState::kStopping);
  EXPECT_EQ(r.sup.cause(), StopCause::kBadSetpoint);
  EXPECT_EQ(r.sup.detail(), "position 0 is NaN");
}

TEST(SafetySupervisor, RepeatedClampingLatchesAStop) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {5.0, 5.0});
  for (int k = 0; k < 4; ++k) r.period_with({100.0, 5.0});  // beyond the soft limit: clamped
  EXPECT_EQ(r.sup.state(), SafetyState::kTracking) << "4 in a row is under the limit of 5";
  r.period_with({100.0, 5.0});
  EXPECT_EQ(r.sup.state(), SafetyState::kStopping);
  EXPECT_EQ(r.sup.cause(), StopCause::kRepeatedClamping);
}

TEST(SafetySupervisor, DdsDeadlineAndLivelinessLatchAndLivelinessPersists) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {5.0, 5.0});
  r.sup.on_liveliness(false, "writer lost");
  EXPECT_EQ(r.sup.cause(), StopCause::kLivelinessLost);
  r.run_until(SafetyState::kStopped, 100, {5.0, 5.0});
  EXPECT_FALSE(r.sup.rearm(r.now).accepted);
  r.sup.on_liveliness(true, "");
  EXPECT_TRUE(r.sup.rearm(r.now).accepted);

  Rig d;
  d.sup.on_dds_deadline_missed(d.now, "before activation");  // not armed: nothing
  EXPECT_FALSE(d.sup.latched());
  d.sup.activate(d.now);
  d.run_until(SafetyState::kTracking, 100, {5.0, 5.0});
  d.sup.on_dds_deadline_missed(d.now, "deadline 30 ms missed");
  EXPECT_EQ(d.sup.cause(), StopCause::kDdsDeadline);
}

TEST(SafetySupervisor, DriveFaultLatchesAndPersists) {
  Rig r;
  r.sup.activate(r.now);
  r.sup.on_drive_fault(true, "overcurrent");
  EXPECT_EQ(r.sup.cause(), StopCause::kDriveFault);
  r.run_until(SafetyState::kStopped, 100, {5.0, 5.0});
  EXPECT_FALSE(r.sup.rearm(r.now).accepted);
  r.sup.on_drive_fault(false, "");
  EXPECT_TRUE(r.sup.rearm(r.now).accepted);
}

TEST(SafetySupervisor, DeactivationRampsOutToStandstill) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {40.0, 40.0});
  for (int k = 0; k < 3; ++k) r.period_with({-20.0, 70.0});
  ASSERT_FALSE(r.env.at_rest());
  r.sup.deactivate();
  EXPECT_EQ(r.sup.state(), SafetyState::kRampingOut);
  r.run_until(SafetyState::kInactive, 100, {}, false);
  EXPECT_TRUE(r.env.at_rest());
  EXPECT_FALSE(r.sup.latched()) << "a deactivation is not a stop";
}

// A normal end of the session (replay end, operator stop, source closed): the joint brakes to standstill
// and holds, and the silence after it is no stop, whatever watches the stream.
TEST(SafetySupervisor, EndOfStreamWhileTrackingBrakesToAHoldAndTheSilenceAfterItStopsNothing) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {40.0, 40.0});
  for (int k = 0; k < 3; ++k) r.period_with({-20.0, 70.0});  // moving when the stream ends
  ASSERT_FALSE(r.env.at_rest());
  r.sup.on_setpoint(r.now, SetpointKind::kEndOfStream, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  EXPECT_EQ(r.sup.ends_of_stream(), 1u);
  for (int k = 0; k < 1000; ++k) EXPECT_EQ(r.period().motion, Motion::kBrake);  // 10 s of silence
  EXPECT_TRUE(r.env.at_rest());
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  // Neither the DDS deadline nor the writer's liveliness (the mapper exits after its stream ended) stops it.
  r.sup.on_dds_deadline_missed(r.now, "deadline missed after the end");
  r.sup.on_liveliness(false, "writer gone after the end");
  r.period();
  EXPECT_FALSE(r.sup.latched());
  EXPECT_EQ(r.sup.stops(), 0u);
}

TEST(SafetySupervisor, AfterEndOfStreamTheNextSessionIsASoftStartAndRearmsTheDeadline) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {10.0, 10.0});
  r.sup.on_setpoint(r.now, SetpointKind::kEndOfStream, {});
  r.run_until(SafetyState::kHolding, 1, {}, false);
  for (int k = 0; k < 100; ++k) r.period();
  // The next session's first setpoint, far from the held posture: a soft start from where the joint stands.
  r.period_with({40.0, 60.0});
  EXPECT_EQ(r.sup.state(), SafetyState::kRampingIn);
  EXPECT_NEAR(r.env.state()[kHip].position_deg, 10.0, 0.1) << "the ramp starts at the held posture";
  r.run_until(SafetyState::kTracking, 100, {40.0, 60.0});
  // ... and a stream that then stops without an end still latches the stop, as before.
  for (int k = 0; k < 10 && !r.sup.latched(); ++k) r.period();
  EXPECT_EQ(r.sup.cause(), StopCause::kSetpointDeadline);
}

TEST(SafetySupervisor, EndOfStreamWhileRampingInOrHoldingHolds) {
  Rig r;
  r.sup.activate(r.now);
  r.period_with({40.0, 60.0});
  ASSERT_EQ(r.sup.state(), SafetyState::kRampingIn);
  r.sup.on_setpoint(r.now, SetpointKind::kEndOfStream, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kHolding);
  for (int k = 0; k < 200; ++k) r.period();
  EXPECT_FALSE(r.sup.latched());
  EXPECT_TRUE(r.env.at_rest());
  // Holding on empty setpoints with the deadline armed: the end disarms it.
  Rig h;
  h.sup.activate(h.now);
  h.run_until(SafetyState::kTracking, 100, {5.0, 5.0});
  h.sup.on_setpoint(h.now, SetpointKind::kEmpty, {});
  h.sup.on_setpoint(h.now, SetpointKind::kEndOfStream, {});
  for (int k = 0; k < 200; ++k) h.period();
  EXPECT_FALSE(h.sup.latched());
  EXPECT_EQ(h.sup.ends_of_stream(), 1u);
  // A second end with nothing in between changes nothing and is not counted again.
  h.sup.on_setpoint(h.now, SetpointKind::kEndOfStream, {});
  EXPECT_EQ(h.sup.ends_of_stream(), 1u);
}

TEST(SafetySupervisor, EndOfStreamNeverReleasesOrPreventsAStop) {
  Rig r;
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {10.0, 10.0});
  r.sup.estop("test");
  r.sup.on_setpoint(r.now, SetpointKind::kEndOfStream, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kStopping) << "an end while stopping is seen, never followed";
  r.run_until(SafetyState::kStopped, 100, {}, false);
  r.sup.on_setpoint(r.now, SetpointKind::kEndOfStream, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kStopped);
  EXPECT_EQ(r.sup.cause(), StopCause::kEStop);
  EXPECT_EQ(r.sup.ends_of_stream(), 0u);
  // A stop after the end (an E-stop while holding) latches as in every other state.
  Rig h;
  h.sup.activate(h.now);
  h.run_until(SafetyState::kTracking, 100, {10.0, 10.0});
  h.sup.on_setpoint(h.now, SetpointKind::kEndOfStream, {});
  h.sup.estop("test");
  EXPECT_EQ(h.sup.cause(), StopCause::kEStop);
  h.sup.on_setpoint(h.now, SetpointKind::kMalformed, {}, "bad");
  EXPECT_EQ(h.sup.cause(), StopCause::kEStop);
}

TEST(SafetySupervisor, EndOfStreamIsIgnoredWhileInactiveOrRampingOut) {
  Rig r;
  r.sup.on_setpoint(r.now, SetpointKind::kEndOfStream, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kInactive);
  r.sup.activate(r.now);
  r.run_until(SafetyState::kTracking, 100, {40.0, 40.0});
  r.sup.deactivate();
  r.sup.on_setpoint(r.now, SetpointKind::kEndOfStream, {});
  EXPECT_EQ(r.sup.state(), SafetyState::kRampingOut);
  r.run_until(SafetyState::kInactive, 100, {}, false);
  EXPECT_EQ(r.sup.ends_of_stream(), 0u);
}

TEST(SafetySupervisor, BadConfigIsRefused) {
  EXPECT_THROW(SafetySupervisor(SupervisorConfig{0.0, 1.0, 5}), InputError);
  EXPECT_THROW(SafetySupervisor(SupervisorConfig{0.03, -1.0, 5}), InputError);
  EXPECT_THROW(SafetySupervisor(SupervisorConfig{0.03, 1.0, 0}), InputError);
}

}  // namespace
}  // namespace rehab::safety
