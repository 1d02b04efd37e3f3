// The cia402 backend's real-time path allocates nothing: after start-up, 200 tracking periods of the backend
// (set_safety, command, step: TPDOs in, the master profile, RPDOs, SYNC, heartbeat) and of the reference
// drive (RPDOs, SYNC, the leg, TPDOs) in one thread call operator new zero times (the global operator new
// replaced in this binary, its own; the count read only inside the window).
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "cia402_test_rig.hpp"

// The replacement's free() matches its malloc(); GCC cannot see that through the inlined library calls.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace rehab::components {
namespace {

using namespace cia402_test;

TEST(Cia402Backend, TwoHundredTrackingPeriodsAllocateNothing) {
  Rig r;
  const long at_construction = g_allocations.load();
  r.start_and_enable();
  EXPECT_GT(g_allocations.load(), at_construction) << "the counter counts (start-up allocates)";
  r.stop_leg_thread();
  Envelope e(r.lim, r.backend->state());
  const JointVector target{r.backend->state()[kHip].position_deg + 5.0,
                           r.backend->state()[kKnee].position_deg + 5.0};
  auto one_period = [&] {
    e.env.track(target);
    r.backend->set_safety(SafetyState::kTracking);
    r.backend->command(e.env.command(), {false, false});
    r.backend->step(0.01);
    r.leg.run_once(0.0, steady_s());  // the drive side in the same thread: RPDOs, SYNC, TPDOs
  };
  one_period();  // warm-up outside the window
  const long before = g_allocations.load();
  for (int k = 0; k < 200; ++k) one_period();
  const long during = g_allocations.load() - before;
  EXPECT_EQ(during, 0) << "operator new calls in 200 periods of the backend and the reference drive";
  EXPECT_EQ(r.backend->fault(), "");
  EXPECT_GT(r.leg.syncs(), 200u);
}

// The same with the SYNC on its own thread (the counter counts every thread's operator new): refresh(), the
// step's hand-over, the thread's RPDOs and SYNC allocate nothing either.
TEST(Cia402Backend, TrackingPeriodsWithTheSyncThreadAllocateNothing) {
  Rig r;
  r.start_and_enable();
  r.stop_leg_thread();
  Envelope e(r.lim, r.backend->state());
  const JointVector target{r.backend->state()[kHip].position_deg + 2.0,
                           r.backend->state()[kKnee].position_deg + 2.0};
  auto one_period = [&] {
    r.backend->refresh();
    e.env.track(target);
    r.backend->set_safety(SafetyState::kTracking);
    r.backend->command(e.env.command(), {false, false});
    r.backend->step(0.01);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // the thread's SYNC
    r.leg.run_once(0.0, steady_s());
  };
  one_period();
  r.backend->start_sync_thread(std::chrono::steady_clock::now() + std::chrono::milliseconds(5), 0.01, 0);
  for (int k = 0; k < 3; ++k) one_period();  // warm-up outside the window
  const std::size_t syncs_before = r.backend->syncs_sent();
  const long before = g_allocations.load();
  for (int k = 0; k < 50; ++k) one_period();
  const long during = g_allocations.load() - before;
  const std::size_t syncs = r.backend->syncs_sent() - syncs_before;
  r.backend->stop_sync_thread();
  EXPECT_EQ(during, 0) << "operator new calls in 50 periods with the SYNC thread";
  EXPECT_GE(syncs, 40u) << "the thread sent the SYNCs";
  EXPECT_EQ(r.backend->fault(), "");
}

}  // namespace
}  // namespace rehab::components
