// The cia402 backend of the actuator bridge against the reference CiA 402 leg, both over the in-process CAN
// bus: start-up (identity, every SDO write read back, 0x6060/0x6061, PDOs), the power state machine driven
// from the safety state, setpoints as target positions bit for bit in counts, measured positions back in
// degrees, the torque measured, the options and drive sets it refuses. The faults:
// cia402_drive_fault_test.cpp.
#include <gtest/gtest.h>

#include "cia402_test_rig.hpp"

namespace rehab::components {
namespace {

using namespace cia402_test;

TEST(Cia402Backend, StartReadsIdentityConfiguresTheDrivesAndTakesThePosture) {
  Rig r;
  r.backend->start();
  EXPECT_EQ(r.backend->identity(kHip).name, "rehab reference CiA 402 hip");
  EXPECT_EQ(r.backend->identity(kKnee).name, "rehab reference CiA 402 knee");
  EXPECT_EQ(r.backend->identity(kKnee).device_type, 0x00020192u);
  ASSERT_EQ(r.log.size(), 2u);
  EXPECT_NE(r.log[0].find("hip drive (node 2): 'rehab reference CiA 402 hip', device type 0x00020192"),
            std::string::npos)
      << r.log[0];
  // The posture the leg started at (0.1, 0.3 rad), measured through 0x6064 and the units.
  // (The reference leg has no brake: unpowered during the start-up's tens of milliseconds it sags a little.)
  EXPECT_NEAR(r.backend->state()[kHip].position_deg, 0.1 * 180 / M_PI, 0.5);
  EXPECT_NEAR(r.backend->state()[kKnee].position_deg, 0.3 * 180 / M_PI, 0.5);
  // What the backend says is the leg's own position, to the count.
  EXPECT_NEAR(r.backend->state()[kKnee].position_deg, r.leg.position_rad(kKnee) * 180 / M_PI, 0.5);
  EXPECT_EQ(r.leg.nmt_state(kHip), canopen::NmtState::kOperational);
  EXPECT_EQ(r.leg.nmt_state(kKnee), canopen::NmtState::kOperational);
  // Inactive: the drives stay in Switch on disabled (controlword 0x0000, disable voltage).
  for (int k = 0; k < 5; ++k) r.period();
  EXPECT_EQ(r.backend->io(kHip).controlword, 0x0000);
  EXPECT_EQ(r.leg.drive_state(kHip), DriveState::kSwitchOnDisabled);
  EXPECT_EQ(r.backend->fault(), "");
}

TEST(Cia402Backend, ActivateClimbsShutdownSwitchOnEnableOperation) {
  Rig r;
  r.backend->start();
  r.backend->set_safety(SafetyState::kHolding);
  // Switch on disabled -> 0x0006 -> Ready to switch on -> 0x0007 -> Switched on -> 0x000F -> Operation
  // enabled.
  std::vector<std::uint16_t> words;
  for (int k = 0; k < 6; ++k) {
    r.period();
    if (words.empty() || words.back() != r.backend->io(kHip).controlword)
      words.push_back(r.backend->io(kHip).controlword);
  }
  EXPECT_EQ(words, (std::vector<std::uint16_t>{0x0006, 0x0007, 0x000F}));
  EXPECT_EQ(r.leg.drive_state(kHip), DriveState::kOperationEnabled);
  EXPECT_EQ(r.leg.drive_state(kKnee), DriveState::kOperationEnabled);
}

TEST(Cia402Backend, SetpointsArriveAsTargetCountsBitForBitAndPositionsComeBack) {
  Rig r;
  r.start_and_enable();
  Envelope e(r.lim, r.backend->state());
  // Move the hip 2 degrees and the knee 3 degrees through the envelope, then hold.
  const JointVector target{r.backend->state()[kHip].position_deg + 2.0,
                           r.backend->state()[kKnee].position_deg + 3.0};
  for (int k = 0; k < 150; ++k) {
    e.env.track(target);
    r.backend->command(e.env.command(), {false, false});
    r.period();
    // The target the leg took at this SYNC is the command in counts, bit for bit:
    // counts = direction * deg * pi/180 * cpr * gear / (2 pi) + offset, rounded (units.hpp).
    for (std::size_t j = 0; j < 2; ++j) {
      const double deg = e.env.command().motion()[j].position_deg;
      const auto& u = r.d.joints[j].units;
      const auto expected = static_cast<std::int32_t>(
          std::llround(u.direction * deg / 360.0 * u.counts_per_revolution * u.gear_ratio) +
          u.zero_offset_counts);
      ASSERT_EQ(r.leg.target_counts(j), expected) << "joint " << j << " period " << k;
    }
  }
  EXPECT_NEAR(r.backend->state()[kHip].position_deg, target[kHip], 0.1);
  EXPECT_NEAR(r.backend->state()[kKnee].position_deg, target[kKnee], 0.1);
  EXPECT_NEAR(r.leg.position_rad(kKnee) * 180 / M_PI, r.backend->state()[kKnee].position_deg, 0.1);
  // The knee's direction is -1 in drives.yaml: its counts are negative for a positive angle.
  EXPECT_LT(r.leg.target_counts(kKnee), 0);
  EXPECT_EQ(r.backend->fault(), "");
}

TEST(Cia402Backend, HandWorkedCountsOfOneDegree) {
  // Hip: cpr 131072, gear 100, direction +1, offset 0: 1 deg = 131072 * 100 / 360 = 36408.888... -> 36409.
  // Knee: direction -1: -36409.
  const cia402::DriveSet d = drives();
  EXPECT_EQ(*cia402::degrees_to_counts(d.joints[kHip].units, 1.0), 36409);
  EXPECT_EQ(*cia402::degrees_to_counts(d.joints[kKnee].units, 1.0), -36409);
}

TEST(Cia402Backend, ALatchedStopBecomesQuickStopThenDisable) {
  Rig r;
  r.start_and_enable();
  r.backend->set_safety(SafetyState::kStopping);
  r.period();
  EXPECT_EQ(r.backend->io(kHip).controlword, 0x0002);  // quick stop
  for (int k = 0; k < 50 && r.leg.drive_state(kHip) != DriveState::kSwitchOnDisabled; ++k) r.period();
  // 0x605A = 2: quick stop ramp, then Switch on disabled.
  EXPECT_EQ(r.leg.drive_state(kHip), DriveState::kSwitchOnDisabled);
  r.backend->set_safety(SafetyState::kStopped);
  r.period();
  EXPECT_EQ(r.backend->io(kHip).controlword, 0x0000);  // disable voltage
  EXPECT_EQ(r.backend->fault(), "");
}

TEST(Cia402Backend, TheInteractionTorqueIsMeasuredInJointNewtonMetres) {
  Rig r;
  r.start_and_enable();
  r.leg.patient_torque({0.0, 30.0});
  for (int k = 0; k < 100; ++k) r.period();
  // Held in place against 30 N m: the drive's torque answers it (per mille of 0.64 N m x gear 100,
  // direction).
  EXPECT_GT(std::abs(r.backend->state()[kKnee].torque_nm), 20.0);
  EXPECT_TRUE(r.backend->measures_torque());
}

TEST(Cia402Backend, BadOptionsAreRefused) {
  Cia402DriveOptions o;
  o.drive_heartbeat_timeout_s = 0.01;  // shorter than the 50 ms heartbeat
  EXPECT_THROW(check_cia402_drive_options(o), InputError);
  o = {};
  o.master_heartbeat_timeout_ms = 20;  // shorter than the 50 ms master heartbeat
  EXPECT_THROW(check_cia402_drive_options(o), InputError);
  o = {};
  o.boot_timeout_s = 0;
  EXPECT_THROW(check_cia402_drive_options(o), InputError);
}

TEST(Cia402Backend, ADriveSetWhoseLimitsLeaveTheCountRangeIsRefused) {
  // 2^30 counts per revolution x 100: the knee's 80 deg hard limit is 2.4e10 counts, beyond int32.
  cia402::DriveSet d = drives();
  d.joints[kKnee].units.counts_per_revolution = 1 << 30;
  can::InProcessBus bus;
  auto end = bus.connect("bridge");
  EXPECT_THROW(Cia402Drive(limits(), d, *end, {}), InputError);
}

TEST(Cia402Backend, NothingIsSentBeforeStart) {
  can::InProcessBus bus;
  auto bridge = bus.connect("bridge");
  auto listener = bus.connect("listener");
  Cia402Drive drive(limits(), drives(), *bridge, {});
  drive.set_safety(SafetyState::kTracking);
  drive.step(0.01);
  EXPECT_FALSE(listener->receive(0.0).has_value()) << "no SYNC, no RPDO before the drives are configured";
  EXPECT_EQ(drive.fault(), "");
}

// The SYNC on its own thread (cia402_drive.hpp): the RPDOs the last step() packed, then the SYNC, at each
// deadline. On the bus, by hand from CiA 301: RPDO1 of node n is COB-ID 0x200 + n (controlword, target
// position: 6 bytes), RPDO2 0x300 + n (velocity offset: 4 bytes), the SYNC 0x080 with no data (no counter).
TEST(Cia402Backend, TheSyncThreadSendsEachPeriodsRpdosThenTheSync) {
  Rig r;
  r.start_and_enable();
  auto observer = r.bus.connect("observer", 8192);
  const std::size_t syncs_before = r.backend->syncs_sent();
  r.backend->step(0.01);  // packs this period's RPDOs (the drive's position: holding)
  r.backend->start_sync_thread(std::chrono::steady_clock::now() + std::chrono::milliseconds(5), 0.01, 0);
  EXPECT_TRUE(r.backend->sync_thread_running());
  EXPECT_EQ(r.backend->sync_thread_report(), "normal scheduling (cia402.sync_priority 0)");
  auto next = std::chrono::steady_clock::now() + std::chrono::milliseconds(10);
  for (int k = 0; k < 30; ++k) {
    r.backend->step(0.01);
    std::this_thread::sleep_until(next);
    next += std::chrono::milliseconds(10);
  }
  r.backend->stop_sync_thread();
  EXPECT_FALSE(r.backend->sync_thread_running());
  // Every SYNC follows the four RPDOs of its period, in the order 0x202, 0x302, 0x203, 0x303.
  std::vector<can::CanFrame> sent;
  while (const auto f = observer->receive(0.0))
    if (f->id == 0x080 || (f->id >= 0x200 && f->id < 0x400)) sent.push_back(*f);
  std::size_t syncs = 0;
  for (std::size_t k = 0; k < sent.size(); ++k) {
    if (sent[k].id != 0x080) continue;
    ++syncs;
    EXPECT_EQ(sent[k].len, 0u);
    ASSERT_GE(k, 4u);
    EXPECT_EQ(sent[k - 4].id, 0x202u);
    EXPECT_EQ(sent[k - 4].len, 6u);
    EXPECT_EQ(sent[k - 3].id, 0x302u);
    EXPECT_EQ(sent[k - 3].len, 4u);
    EXPECT_EQ(sent[k - 2].id, 0x203u);
    EXPECT_EQ(sent[k - 1].id, 0x303u);
  }
  EXPECT_GE(syncs, 20u) << "about one per step over 30 steps";
  EXPECT_EQ(syncs, r.backend->syncs_sent() - syncs_before) << "step() sent none while the thread ran";
  EXPECT_EQ(r.backend->withheld_sync_periods(), 0u);
  EXPECT_EQ(r.backend->fault(), "");
  EXPECT_EQ(r.backend->io(kHip).state, DriveState::kOperationEnabled) << "the drives took the SYNCs";
  // Stopped, step() sends RPDOs and SYNC itself again.
  r.backend->step(0.01);
  EXPECT_EQ(r.backend->syncs_sent() - syncs_before, syncs + 1);
}

TEST(Cia402Backend, TheSyncThreadsArgumentsAreChecked) {
  Rig r;
  // Before start(): nothing configured to send.
  EXPECT_THROW(r.backend->start_sync_thread(std::chrono::steady_clock::now(), 0.01, 0), InputError);
  r.start_and_enable();
  const auto t = std::chrono::steady_clock::now();
  EXPECT_THROW(r.backend->start_sync_thread(t, 0.0, 0), InputError);
  EXPECT_THROW(r.backend->start_sync_thread(t, -0.01, 0), InputError);
  EXPECT_THROW(r.backend->start_sync_thread(t, 0.01, -1), InputError);
  try {
    r.backend->start_sync_thread(t, 0.01, 100);
    ADD_FAILURE() << "priority 100 taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cia402.sync_priority: 100 is outside 0..99"), std::string::npos)
        << e.what();
  }
  r.backend->start_sync_thread(t, 0.01, 0);
  EXPECT_THROW(r.backend->start_sync_thread(t, 0.01, 0), InputError) << "already running";
  r.backend->release(3, 0.01);  // stops the thread
  EXPECT_FALSE(r.backend->sync_thread_running());
}

TEST(Cia402Backend, TheSyncThreadSaysHowItIsScheduled) {
  Rig r;
  r.start_and_enable();
  r.backend->start_sync_thread(std::chrono::steady_clock::now(), 0.01, 10);
  const std::string how = r.backend->sync_thread_report();
  // Either granted (root, CAP_SYS_NICE, an RLIMIT_RTPRIO of 10 or more) or refused with the reason and
  // what to do: never silent.
  EXPECT_TRUE(how == "SCHED_FIFO priority 10" || (how.find("SCHED_FIFO priority 10 not permitted (") == 0 &&
                                                  how.find("CAP_SYS_NICE") != std::string::npos))
      << how;
  r.backend->stop_sync_thread();
}

}  // namespace
}  // namespace rehab::components
