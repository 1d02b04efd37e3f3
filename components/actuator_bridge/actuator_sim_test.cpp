// The simulated exoskeleton joints: tracking, limits, hold, protective stop.
#include "actuator_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace rehab::components {
namespace {

std::array<JointLimits, kActuatedJoints> limits() { return {{{-20.0, 40.0, 200.0}, {0.0, 70.0, 300.0}}}; }

TEST(ActuatorSim, CriticallyDampedStepSettlesWithoutOvershoot) {
  ActuatorSim sim(limits(), {4.0, 1.0}, 10, {0.0, 10.0});
  LimitGuard guard(limits());
  EXPECT_EQ(sim.set_reference({20.0, 30.0}, guard), GuardVerdict::kPass);
  double max_hip = 0.0;
  for (int i = 0; i < 200; ++i) {  // 2 s at 100 Hz
    sim.step(0.01);
    max_hip = std::max(max_hip, sim.state()[0].position_deg);
  }
  EXPECT_NEAR(sim.state()[0].position_deg, 20.0, 1e-3);
  EXPECT_NEAR(sim.state()[1].position_deg, 30.0, 1e-3);
  EXPECT_LE(max_hip, 20.0 + 1e-9);
}

TEST(ActuatorSim, VelocityAndPositionLimitsHold) {
  ActuatorSim sim(limits(), {20.0, 0.2}, 10, {0.0, 0.0});
  LimitGuard guard(limits());
  EXPECT_EQ(sim.set_reference({100.0, -50.0}, guard), GuardVerdict::kClamped);
  EXPECT_EQ(sim.reference()[0], 40.0);
  EXPECT_EQ(sim.reference()[1], 0.0);
  for (int i = 0; i < 300; ++i) {
    sim.step(0.01);
    for (std::size_t j = 0; j < kActuatedJoints; ++j) {
      EXPECT_LE(std::abs(sim.state()[j].velocity_deg_s), limits()[j].max_velocity_deg_s);
      EXPECT_GE(sim.state()[j].position_deg, limits()[j].min_deg);
      EXPECT_LE(sim.state()[j].position_deg, limits()[j].max_deg);
    }
  }
}

TEST(ActuatorSim, HoldStopsWhereItIs) {
  ActuatorSim sim(limits(), {4.0, 1.0}, 10, {0.0, 10.0});
  LimitGuard guard(limits());
  (void)sim.set_reference({30.0, 60.0}, guard);
  for (int i = 0; i < 10; ++i) sim.step(0.01);
  sim.hold();
  const double held = sim.reference()[0];
  for (int i = 0; i < 300; ++i) sim.step(0.01);
  EXPECT_NEAR(sim.state()[0].velocity_deg_s, 0.0, 1e-6);
  EXPECT_NEAR(sim.state()[0].position_deg, held, 2.0);  // decelerates from where it was held
}

TEST(ActuatorSim, NonFiniteReferenceLatchesProtectiveStop) {
  ActuatorSim sim(limits(), {4.0, 1.0}, 10, {0.0, 10.0});
  LimitGuard guard(limits());
  EXPECT_EQ(sim.set_reference({std::nan(""), 0.0}, guard), GuardVerdict::kStop);
  EXPECT_TRUE(sim.stopped());
  EXPECT_EQ(sim.set_reference({10.0, 10.0}, guard), GuardVerdict::kStop);
  EXPECT_EQ(sim.reference()[0], 0.0);
  sim.reset_stop();
  EXPECT_EQ(sim.set_reference({10.0, 10.0}, guard), GuardVerdict::kPass);
}

TEST(ActuatorSim, RejectsInconsistentConfiguration) {
  auto bad = limits();
  bad[0].min_deg = 50.0;
  EXPECT_THROW(ActuatorSim(bad, {4.0, 1.0}, 10, {0.0, 10.0}), std::invalid_argument);
  EXPECT_THROW(ActuatorSim(limits(), {0.0, 1.0}, 10, {0.0, 10.0}), std::invalid_argument);
  EXPECT_THROW(ActuatorSim(limits(), {4.0, 1.0}, 0, {0.0, 10.0}), std::invalid_argument);
  EXPECT_THROW(ActuatorSim(limits(), {4.0, 1.0}, 10, {0.0, -5.0}), std::invalid_argument);
}

}  // namespace
}  // namespace rehab::components
