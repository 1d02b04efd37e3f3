// The cia402 backend's faults against the reference CiA 402 leg over the in-process CAN bus (label fault): a
// drive's heartbeat lost (within 3 periods), an EMCY naming its code (reset only on request), a resisting
// leg's following error, the bridge silent (the drive's abort-connection reaction), an SDO abort and a
// silent node at start, a CAN send failing.
#include <gtest/gtest.h>

#include "cia402_test_rig.hpp"

namespace rehab::components {
namespace {

using namespace cia402_test;

TEST(Cia402Backend, DriveHeartbeatLostIsAFaultWithinThreePeriodsOfItsTimeout) {
  Cia402DriveOptions o;
  o.drive_heartbeat_ms = 10;
  o.drive_heartbeat_timeout_s = 0.03;  // three control periods
  Rig r(o);
  r.start_and_enable();
  r.leg.silence_heartbeat(kKnee);
  const double silenced = steady_s();
  int periods = 0;
  while (r.backend->fault().empty() && periods < 100) {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ++periods;
  }
  const double took = steady_s() - silenced;
  EXPECT_NE(r.backend->fault().find("knee drive (node 3): heartbeat lost"), std::string::npos)
      << r.backend->fault();
  // The last heartbeat came at most 10 ms before the silence; lost after 30 ms; seen at the next period.
  EXPECT_LE(took, 0.03 + 0.03) << periods << " periods";
}

TEST(Cia402Backend, EmcyNamesTheCodeAndRearmResetsOnlyOnRequest) {
  Rig r;
  r.start_and_enable();
  r.leg.raise_fault(kHip, 0x2310);  // continuous over-current
  for (int k = 0; k < 5; ++k) r.period();
  const std::string f = r.backend->fault();
  EXPECT_NE(f.find("hip drive (node 2): drive_fault"), std::string::npos) << f;
  EXPECT_NE(f.find("EMCY 0x2310"), std::string::npos) << f;
  EXPECT_NE(f.find("error register 0x01"), std::string::npos) << f;
  // No reset without a request: the drive stays in Fault, bit 7 low.
  for (int k = 0; k < 5; ++k) r.period();
  EXPECT_EQ(r.leg.drive_state(kHip), DriveState::kFault);
  EXPECT_EQ(r.backend->io(kHip).controlword & 0x0080, 0);
  // The rearm's request: the rising edge of bit 7, the drive leaves Fault, the fault clears.
  r.backend->set_safety(SafetyState::kStopped);
  r.backend->request_fault_reset();
  r.period();
  EXPECT_EQ(r.backend->io(kHip).controlword, 0x0080);
  for (int k = 0; k < 5; ++k) r.period();
  EXPECT_EQ(r.leg.drive_state(kHip), DriveState::kSwitchOnDisabled);
  EXPECT_FALSE(r.backend->fault_reset_requested());
  EXPECT_EQ(r.backend->fault(), "");
}

TEST(Cia402Backend, FollowingErrorOfAResistingLegFaultsTheDrive) {
  Rig r;
  r.start_and_enable();
  // A patient holding the knee against far more than the drive's torque limit, while the command moves.
  r.leg.patient_torque({0.0, -400.0});
  Envelope e(r.lim, r.backend->state());
  const JointVector target{r.backend->state()[kHip].position_deg,
                           r.backend->state()[kKnee].position_deg + 30.0};
  for (int k = 0; k < 300 && r.backend->fault().empty(); ++k) {
    e.env.track(target);
    r.backend->command(e.env.command(), {false, false});
    r.period();
  }
  const std::string f = r.backend->fault();
  EXPECT_NE(f.find("knee drive (node 3): drive_fault"), std::string::npos) << f;
  EXPECT_NE(f.find("EMCY 0x8611"), std::string::npos) << f;  // following error
  // Re-arm while the patient still resists: the reset takes the drive out of Fault, the fault of this
  // request clears; enabling again and moving faults again (the cause persists).
}

TEST(Cia402Backend, TheBridgeSilentTriggersTheDrivesAbortConnectionReaction) {
  Rig r;
  r.start_and_enable();
  // No more periods (the bridge died): the drives' 0x1016 (150 ms) expires, 0x6007 = 1 -> Fault.
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_TRUE(r.leg.master_lost(kHip));
  EXPECT_EQ(r.leg.drive_state(kHip), DriveState::kFault);
  EXPECT_EQ(r.leg.drive_state(kKnee), DriveState::kFault);
}

TEST(Cia402Backend, AnSdoAbortAtStartNamesTheJointNodeAndObject) {
  Rig r;
  r.leg.sdo_abort(0x6065, 0, 0x06090030);
  try {
    r.backend->start();
    FAIL() << "start() accepted an aborted 0x6065 write";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("hip drive (node 2)"), std::string::npos) << m;
    EXPECT_NE(m.find("6065"), std::string::npos) << m;
    EXPECT_NE(m.find("06090030"), std::string::npos) << m;
  }
}

TEST(Cia402Backend, ASilentNodeAtStartIsAnErrorNamingIt) {
  Cia402DriveOptions o;
  o.boot_timeout_s = 0.2;
  Rig r(o);
  r.leg.silence_heartbeat(kHip);
  EXPECT_THROW(r.backend->start(), InputError);
}

TEST(Cia402Backend, ACanSendFailureIsAFaultWhileItLasts) {
  Rig r;
  r.start_and_enable();
  r.bridge_bus.fail = true;
  r.backend->step(0.01);
  EXPECT_NE(r.backend->fault().find("CAN: system error"), std::string::npos) << r.backend->fault();
  r.bridge_bus.fail = false;
  r.period();
  EXPECT_EQ(r.backend->fault(), "");
}

TEST(Cia402Backend, AResistingLegFaultsTheDriveAgainAfterTheReset) {
  Rig r;
  r.start_and_enable();
  r.leg.patient_torque({0.0, -400.0});
  auto move_until_fault = [&] {
    Envelope e(r.lim, r.backend->state());
    const JointVector target{r.backend->state()[kHip].position_deg,
                             r.backend->state()[kKnee].position_deg + 30.0};
    for (int k = 0; k < 300 && r.backend->fault().empty(); ++k) {
      e.env.track(target);
      r.backend->command(e.env.command(), {false, false});
      r.period();
    }
  };
  move_until_fault();
  ASSERT_NE(r.backend->fault().find("EMCY 0x8611"), std::string::npos) << r.backend->fault();
  // The re-arm's reset: the drive leaves Fault, the fault clears while it stands disabled.
  r.backend->set_safety(SafetyState::kStopped);
  r.backend->request_fault_reset();
  for (int k = 0; k < 5; ++k) r.period();
  EXPECT_EQ(r.backend->fault(), "");
  // Enabled again, the patient still resisting: the drive holds where the joint is (no command yet), is
  // pushed off and faults again (the cause persists).
  r.backend->set_safety(SafetyState::kHolding);
  for (int k = 0; k < 10 && r.backend->io(kKnee).state != DriveState::kOperationEnabled; ++k) r.period();
  ASSERT_EQ(r.backend->io(kKnee).state, DriveState::kOperationEnabled);
  for (int k = 0; k < 100 && r.backend->fault().empty(); ++k) r.period();
  EXPECT_NE(r.backend->fault().find("knee drive (node 3): drive_fault"), std::string::npos)
      << r.backend->fault();
}

TEST(Cia402Backend, ADriveOffTheBusIsAHeartbeatFaultOfBothJoints) {
  Cia402DriveOptions o;
  o.drive_heartbeat_ms = 10;
  o.drive_heartbeat_timeout_s = 0.03;
  Rig r(o);
  r.start_and_enable();
  r.leg.bus_off();
  for (int k = 0; k < 20 && r.backend->fault().find("knee") == std::string::npos; ++k) {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_NE(r.backend->fault().find("hip drive (node 2): heartbeat lost"), std::string::npos)
      << r.backend->fault();
  EXPECT_NE(r.backend->fault().find("knee drive (node 3): heartbeat lost"), std::string::npos)
      << r.backend->fault();
}

TEST(Cia402Backend, ATorqueSpikeShowsInTheMeasuredJointTorque) {
  Rig r;
  r.start_and_enable();
  for (int k = 0; k < 20; ++k) r.period();
  const double before = std::abs(r.backend->state()[kKnee].torque_nm);
  r.leg.torque_spike(kKnee, 50.0, 30);
  double peak = 0.0;
  for (int k = 0; k < 30; ++k) {
    r.period();
    peak = std::max(peak, std::abs(r.backend->state()[kKnee].torque_nm));
  }
  // 0x6077 is the torque of the drive's last substep at each SYNC: the position loop answers the spike's
  // displacement within the period, so the sampled torque rises by less than the 50 N m spike (about 16).
  EXPECT_GT(peak, before + 10.0) << "before " << before << " N m";
  EXPECT_LE(peak, 64.0 + 0.1) << "the knee drive's 0x6072 limit: 1000 per mille of 0.64 N m x 100";
}

// The SYNC thread and a control loop that stops: the last RPDOs go out with kMaxStaleSyncPeriods more
// SYNCs, then nothing, until step() runs again (the drive holds on its own clock, as when the bridge stops).
TEST(Cia402Backend, TheSyncThreadWithholdsTheSyncWhenTheControlStepStops) {
  Rig r;
  r.start_and_enable();
  r.backend->step(0.01);
  r.backend->start_sync_thread(std::chrono::steady_clock::now() + std::chrono::milliseconds(2), 0.01, 0);
  for (int k = 0; k < 5; ++k) {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  r.backend->step(0.01);
  // Read at once after the last step, not a period later: the SYNC thread would have sent the SYNC with
  // those RPDOs, and perhaps the first stale one, before the count (seen: 2 counted of the 3 stale).
  const std::size_t at_last_step = r.backend->syncs_sent();
  // No step() for 15 periods: at most the one SYNC with the last RPDOs plus kMaxStaleSyncPeriods stale.
  for (int k = 0; k < 150 && r.backend->withheld_sync_periods() < 3; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const std::size_t stalled = r.backend->syncs_sent() - at_last_step;
  EXPECT_LE(stalled, static_cast<std::size_t>(1 + kMaxStaleSyncPeriods));
  EXPECT_GE(stalled, static_cast<std::size_t>(kMaxStaleSyncPeriods));
  EXPECT_GE(r.backend->withheld_sync_periods(), 3u);
  EXPECT_GE(r.backend->stale_sync_periods(), static_cast<std::uint64_t>(kMaxStaleSyncPeriods));
  // A step again: the SYNCs resume.
  const std::size_t before = r.backend->syncs_sent();
  for (int k = 0; k < 5; ++k) {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(r.backend->syncs_sent() - before, 3u);
  r.backend->stop_sync_thread();
}

// A drive silent while the SYNC runs on its own thread: the heartbeat is still watched by step(), the
// fault within 3 periods of its timeout as without the thread.
TEST(Cia402Backend, DriveHeartbeatLostWithTheSyncThreadIsAFaultWithinThreePeriodsOfItsTimeout) {
  Cia402DriveOptions o;
  o.drive_heartbeat_ms = 10;
  o.drive_heartbeat_timeout_s = 0.03;
  Rig r(o);
  r.start_and_enable();
  r.backend->step(0.01);
  r.backend->start_sync_thread(std::chrono::steady_clock::now() + std::chrono::milliseconds(5), 0.01, 0);
  r.leg.silence_heartbeat(kKnee);
  int periods = 0;
  while (r.backend->fault().empty() && periods < 100) {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ++periods;
  }
  EXPECT_NE(r.backend->fault().find("knee drive (node 3): heartbeat lost"), std::string::npos)
      << r.backend->fault();
  // Periods, not time: lost after 3 (30 ms), seen at the next step; one more for the last heartbeat's age.
  EXPECT_LE(periods, 3 + 2);
  r.backend->stop_sync_thread();
}

// The SYNC thread's send failing (a bus-off controller, ENOBUFS): a CAN fault at the next step, cleared
// when the sends succeed again.
TEST(Cia402Backend, ASyncThreadSendFailureIsACanFaultWhileItLasts) {
  Cia402DriveOptions o;
  o.master_heartbeat_period_s = 60;  // the bridge's heartbeat not due: the failure seen is the thread's
  o.master_heartbeat_timeout_ms = 0;
  Rig r(o);
  r.start_and_enable();
  r.backend->step(0.01);
  r.backend->start_sync_thread(std::chrono::steady_clock::now() + std::chrono::milliseconds(2), 0.01, 0);
  r.bridge_bus.fail = true;
  for (int k = 0; k < 50 && r.backend->fault().find("CAN: ") == std::string::npos; ++k) {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_NE(r.backend->fault().find("CAN: "), std::string::npos) << r.backend->fault();
  r.bridge_bus.fail = false;
  for (int k = 0; k < 50 && r.backend->fault().find("CAN: ") != std::string::npos; ++k) {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(r.backend->fault().find("CAN: "), std::string::npos) << r.backend->fault();
  r.backend->stop_sync_thread();
}

// The TPDO watchdog (cia402.tpdo_timeout_periods): a drive that stops answering the SYNC is silent after
// that many steps without its TPDO1, whatever its heartbeat time, and refresh() shows it before the step.
TEST(Cia402Backend, ADriveWithoutTpdosForTwoPeriodsIsSilentAndRefreshShowsItBeforeTheStep) {
  Cia402DriveOptions o;
  o.tpdo_timeout_periods = 2;
  o.drive_heartbeat_ms = 10;
  o.drive_heartbeat_timeout_s = 0.3;  // the heartbeat alone would take 30 periods
  Rig r(o);
  r.start_and_enable();
  auto one_period = [&] {
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  };
  for (int k = 0; k < 5; ++k) {
    r.backend->refresh();
    one_period();
  }
  EXPECT_EQ(r.backend->fault(), "") << "a drive that answers every SYNC is not silent";
  r.leg.silence_heartbeat(kKnee);
  int periods = 0;
  for (; periods < 20; ++periods) {
    r.backend->refresh();
    if (!r.backend->fault().empty()) break;
    one_period();
  }
  // The SYNC of the period before the silence may still be answered (missed 0), the next two not (missed 1,
  // 2): seen at the second or third refresh.
  EXPECT_GE(periods, 1);
  EXPECT_LE(periods, 3);
  EXPECT_NE(r.backend->fault().find("knee drive (node 3): silent: no TPDO1 for 2 periods"), std::string::npos)
      << r.backend->fault();
  EXPECT_EQ(r.backend->fault().find("hip drive"), std::string::npos) << r.backend->fault();
  EXPECT_EQ(r.backend->fault().find("heartbeat lost"), std::string::npos) << "before the heartbeat's 300 ms";
}

TEST(Cia402Backend, TheTpdoWatchdogIsOffByDefaultAndItsRangeChecked) {
  Cia402DriveOptions o;
  o.drive_heartbeat_ms = 10;
  o.drive_heartbeat_timeout_s = 0.3;
  Rig r(o);
  r.start_and_enable();
  r.leg.silence_heartbeat(kKnee);
  for (int k = 0; k < 5; ++k) {
    r.backend->refresh();
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(r.backend->fault(), "") << "off: 5 periods without TPDOs are not yet the 300 ms heartbeat";
  Cia402DriveOptions bad;
  bad.tpdo_timeout_periods = -1;
  EXPECT_THROW(check_cia402_drive_options(bad), InputError);
  bad.tpdo_timeout_periods = 1001;
  EXPECT_THROW(check_cia402_drive_options(bad), InputError);
}

}  // namespace
}  // namespace rehab::components
