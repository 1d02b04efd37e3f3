// The harness's hold on the processes a test starts (harness.hpp Child): killed and reaped on every way out
// of the test, a failed ASSERT_* and an exception included, with what they started in their process group;
// killed by the kernel when the test process itself dies without running destructors. No DDS: /bin/sh and
// sleep stand in for the rig's processes.
#include "harness.hpp"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

namespace rehab::components::dds_test {
namespace {

// Gone: no such process, or a zombie not reaped by its new parent yet (init reaps it).
bool gone(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const std::size_t close = text.rfind(')');
  return text.empty() || close == std::string::npos || text.compare(close + 2, 1, "Z") == 0;
}

bool gone_within(pid_t pid, std::chrono::milliseconds timeout) {
  const auto end = SteadyClock::now() + timeout;
  while (!gone(pid)) {
    if (SteadyClock::now() >= end) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("rehab_harness_" + name + "_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

// The pid a shell child wrote into `file` (its background sleep), 0 until it has.
pid_t pid_in(const fs::path& file) {
  std::ifstream in(file);
  long pid = 0;
  in >> pid;
  return static_cast<pid_t>(pid);
}

pid_t wait_pid_in(const fs::path& file) {
  const auto end = SteadyClock::now() + 10s;
  pid_t pid = 0;
  while ((pid = pid_in(file)) <= 0 && SteadyClock::now() < end) std::this_thread::sleep_for(10ms);
  return pid;
}

// A child that starts a grandchild in its own process group and writes the grandchild's pid into `pid_file`.
std::vector<std::string> shell_with_grandchild(const fs::path& pid_file) {
  return {"/bin/sh", "-c",
          "sleep 60 & echo $! > " + pid_file.string() + ".tmp && mv " + pid_file.string() + ".tmp " +
              pid_file.string() + "; wait"};
}

// Set by the statements under EXPECT_FATAL_FAILURE, which may use no local variable.
pid_t g_child = 0;
pid_t g_grandchild = 0;
fs::path g_dir;

void start_then_fail_an_assertion() {
  Child c("failing", shell_with_grandchild(g_dir / "failing.pid"), g_dir / "failing.log");
  g_child = c.pid();
  g_grandchild = wait_pid_in(g_dir / "failing.pid");
  ASSERT_TRUE(false) << "a failed assertion with a child running";
}

TEST(Harness, AFailedAssertionKillsAndReapsTheChildAndItsGroup) {
  g_dir = temp_dir("assert");
  EXPECT_FATAL_FAILURE(start_then_fail_an_assertion(), "a failed assertion with a child running");
  ASSERT_GT(g_child, 0);
  ASSERT_GT(g_grandchild, 0) << "the shell never wrote its sleep's pid";
  EXPECT_TRUE(gone(g_child)) << "the child outlived the failed assertion";
  EXPECT_FALSE(LiveChildren::instance().live(g_child)) << "the child was not reaped";
  EXPECT_TRUE(gone_within(g_grandchild, 2s)) << "what the child started in its group outlived it";
  fs::remove_all(g_dir);
}

TEST(Harness, AnExceptionKillsAndReapsTheChild) {
  const fs::path dir = temp_dir("throw");
  pid_t child = 0;
  try {
    Child c("throwing", {"/bin/sleep", "60"}, dir / "throwing.log");
    child = c.pid();
    throw std::runtime_error("thrown with a child running");
  } catch (const std::runtime_error&) {
  }
  ASSERT_GT(child, 0);
  EXPECT_TRUE(gone(child));
  EXPECT_FALSE(LiveChildren::instance().live(child));
  fs::remove_all(dir);
}

// The test process killed with SIGKILL (as ctest's timeout does): no destructor runs, the kernel's death
// signal (PR_SET_PDEATHSIG) kills the child. The "test process" is a forked copy of this one, started before
// any thread of this test, that starts a child and waits to be killed.
TEST(Harness, AKilledTestProcessTakesItsChildrenWithIt) {
  const fs::path dir = temp_dir("killed");
  const fs::path pid_file = dir / "child.pid";
  const pid_t test_process = fork();
  ASSERT_GE(test_process, 0) << std::strerror(errno);
  if (test_process == 0) {
    try {
      Child c("orphan", {"/bin/sleep", "60"}, dir / "orphan.log");
      std::ofstream(dir / "child.tmp") << c.pid() << "\n";
      fs::rename(dir / "child.tmp", pid_file);
      pause();
    } catch (...) {
    }
    _exit(1);
  }
  const pid_t child = wait_pid_in(pid_file);
  kill(test_process, SIGKILL);
  int status = 0;
  waitpid(test_process, &status, 0);
  ASSERT_GT(child, 0) << "the forked test process never started its child";
  EXPECT_TRUE(gone_within(child, 2s)) << "the child outlived its killed test process";
  fs::remove_all(dir);
}

// A child that exits by itself is reaped by poll(); its pid leaves LiveChildren, so a Watchdog never kills a
// reused pid; the exit status is its own.
TEST(Harness, AChildThatExitsIsReapedWithItsStatus) {
  const fs::path dir = temp_dir("exit");
  Child c("exits", {"/bin/sh", "-c", "exit 3"}, dir / "exits.log");
  EXPECT_EQ(c.wait_for_exit(10s), 3);
  EXPECT_FALSE(LiveChildren::instance().live(c.pid()));
  Child k("killed", {"/bin/sleep", "60"}, dir / "killed.log");
  k.signal(SIGTERM);
  EXPECT_EQ(k.wait_for_exit(10s), 128 + SIGTERM);
  EXPECT_THROW(Child("missing", {"/no/such/program"}, dir / "missing.log"), std::runtime_error);
  fs::remove_all(dir);
}

// A test that hangs outside every bounded wait (the CiA 402 test, twice: docs/RELIABILITY.md) is aborted by
// its watchdog, which first prints every thread's stack: a hang then says where it was.
TEST(HarnessDeathTest, AHungTestIsAbortedByItsWatchdogWithEveryThreadsStack) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        std::thread stuck([] { pause(); });  // a thread blocked for good, as in a hang
        stuck.detach();
        Watchdog watchdog(1s);
        std::this_thread::sleep_for(30s);
      },
      "watchdog: test exceeded 1 s.*--- thread [0-9]+ ---");
}

}  // namespace
}  // namespace rehab::components::dds_test
