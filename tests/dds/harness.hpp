// Test harness of the DDS integration tests: child processes with logs, a watchdog that kills them, and a
// thread-safe collector for reader callbacks.
//
// DDS domain ids: every multi-process test has its own, so ctest can run them in parallel. Fast DDS (and
// Cyclone) derive the RTPS ports from the id: 7400 + 250 x id + up to 73 for 32 participants. Ids above 100
// reach Linux's ephemeral port range (32768 and up), where any process's outgoing socket can hold a port
// a test needs, so every test stays at 100 or below. Ranges by test file:
//   0-5, 7   left to users
//   6        udp_test.cpp's CiA 402 test (fixed)
//   8        session_end_test.cpp     (fixed: run alone, RUN_SERIAL, with the pipeline tests)
//   9        tools/rig demo
//   10-29    pipeline_test.cpp        (10 + pid % 20)
//   30-49    bag_test.cpp             (record/play 30 + pid % 5, recorder start orders 35 + pid % 5,
//                                     refusals 40 + pid % 5, the demo's session layout 45 + pid % 5)
//   50-69    udp_test.cpp             (sensor 50 + pid % 10, drive 60 + pid % 5, drive sim 65 + pid % 5)
//   70-74    cyclone_interop_test.cpp (70 + pid % 5)
//   75-79    components/console/test (75 the protocol, 76 the faults, 77 the browser, 78 security; fixed)
//   80-84    calibration_test.cpp     (80 + pid % 5)
//   85-89    imu_test.cpp             (fixed per test: 85 live angles, 86 the arm alone, 87 bad
//                                     calibrations, 88 the MVN source; 89 free)
//   90-94    rig_tools_test.cpp       (fixed per test)
//   95       safety_fault_test.cpp    (every test: they run alone, RUN_SERIAL)
//   96       cli_test.cpp RehabCliSafety (rehab-mapper refusing a model file)
//   97       model_check_test.cpp (rehab-mapper refusing a topic model)
//   98-100   security_test.cpp (98 the secure session, 99 intruders, 100 refused certificates; its capture
//            test runs in network namespaces of its own)
//   101      components/runtime/test/node_test.cpp (one participant in process: its ports, 7400 + 250 x 101 +
//            up to 73, still end below 32768)
// The multi-host tests (multihost_test.cpp, label netns) use domain 7 inside network namespaces of their own,
// with UDP-only profiles: isolated from the loopback of the tests above (no shared memory, which namespaces
// share).
#pragma once

#include <execinfo.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rehab/components/messages.hpp"
#include "rehab/core/trial.hpp"
#include "rehab_msgs/msg/ActuatorSafety.h"
#include "sensor_msgs/msg/JointState.h"

extern char** environ;

namespace rehab::components::dds_test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using SteadyClock = std::chrono::steady_clock;

// Every child process of this test process not reaped yet, by pid: what a Watchdog kills. A pid stays in it
// until waitpid has reaped it, so it can never name another process (a reaped pid may be reused).
class LiveChildren final {
 public:
  static LiveChildren& instance() {
    static LiveChildren live;
    return live;
  }
  void add(pid_t pid) {
    std::lock_guard<std::mutex> lock(mutex_);
    pids_.push_back(pid);
  }
  // Once `pid` has exited (waiting for it when `block`): SIGKILL to what it left in its process group (while
  // it is a zombie, so the group's id is still its own), then reaps it and drops it. Its wait status, or
  // nullopt when it still runs. Under the lock, so that kill_all never signals a pid being reaped.
  std::optional<int> reap(pid_t pid, bool block) {
    std::lock_guard<std::mutex> lock(mutex_);
    siginfo_t info{};
    int r;
    while ((r = waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOWAIT | (block ? 0 : WNOHANG))) <
               0 &&
           errno == EINTR) {
    }
    if (r == 0 && info.si_pid == 0) return std::nullopt;  // WNOHANG: still running
    kill(-pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    pids_.erase(std::remove(pids_.begin(), pids_.end(), pid), pids_.end());
    return status;
  }
  // SIGKILL to each live child's process group (the child and what it started in its group).
  void kill_all() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (pid_t p : pids_) {
      kill(-p, SIGKILL);
      kill(p, SIGKILL);
    }
  }
  bool live(pid_t pid) {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::find(pids_.begin(), pids_.end(), pid) != pids_.end();
  }

 private:
  std::mutex mutex_;
  std::vector<pid_t> pids_;
};

// A child process with its output in a log file, owned by this object: on every way out of the scope that
// holds it (a return, a failed ASSERT_*, an exception) the destructor kills it (SIGKILL to its process
// group) and reaps it. It runs in a process group of its own, so the kill reaches what it started there too,
// and it gets SIGKILL from the kernel when this test process dies without running destructors (a crash,
// std::abort, ctest's timeout kill: PR_SET_PDEATHSIG). The death signal is tied to the thread that started
// the child: start children on the test's main thread, not on one that ends before they should.
class Child final {
 public:
  Child(const std::string& name, std::vector<std::string> args, const fs::path& log)
      : name_(name), log_(log) {
    if (args.empty()) throw std::invalid_argument("Child " + name + ": no command");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string log_path = log.string();
    int report[2];
    if (pipe2(report, O_CLOEXEC) != 0)
      throw std::runtime_error("cannot start " + args[0] + ": pipe: " + std::strerror(errno));
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) exec_child(argv.data(), log_path.c_str(), report[1], parent);  // never returns
    const int fork_errno = errno;
    close(report[1]);
    int rc = pid_ < 0 ? fork_errno : 0;
    if (pid_ > 0) {
      LiveChildren::instance().add(pid_);
      int child_errno = 0;
      ssize_t n;
      while ((n = read(report[0], &child_errno, sizeof child_errno)) < 0 && errno == EINTR) {
      }
      if (n == static_cast<ssize_t>(sizeof child_errno)) {  // exec failed: the child exits 127
        rc = child_errno;
        LiveChildren::instance().reap(pid_, true);
        exited_ = true;
      }
    }
    close(report[0]);
    if (rc != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  }
  ~Child() { stop(); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  // Kills it (and its process group) unless it has exited, and reaps it.
  void stop() {
    if (exited_ || pid_ <= 0) return;
    kill(-pid_, SIGKILL);
    kill(pid_, SIGKILL);
    LiveChildren::instance().reap(pid_, true);
    exited_ = true;
    status_ = 128 + SIGKILL;
  }

  // Exit status once it has exited (128 + signal when killed by one).
  std::optional<int> poll() {
    if (exited_) return status_;
    const auto status = LiveChildren::instance().reap(pid_, false);
    if (!status) return std::nullopt;
    exited_ = true;
    status_ = WIFEXITED(*status) ? WEXITSTATUS(*status) : 128 + WTERMSIG(*status);
    return status_;
  }
  std::optional<int> wait_for_exit(std::chrono::milliseconds timeout) {
    const auto end = SteadyClock::now() + timeout;
    while (SteadyClock::now() < end) {
      if (auto s = poll()) return s;
      std::this_thread::sleep_for(20ms);
    }
    return poll();
  }
  std::string log() const {
    std::ifstream in(log_);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  void signal(int sig) const {
    if (!exited_) kill(pid_, sig);
  }

 private:
  // In the forked child, before exec: only async-signal-safe calls. Its own process group, every signal
  // unblocked, the log on stdout and stderr, SIGKILL when the test process dies; exec's errno goes back on
  // `report_fd` (close-on-exec: a successful exec closes it and the parent reads nothing).
  [[noreturn]] static void exec_child(char* const* argv, const char* log, int report_fd, pid_t parent) {
    setpgid(0, 0);
    // The ordinary policy, whatever the spawning thread's: a tool started from a test thread at real-time
    // priority (RealtimeScope) would otherwise run at the components' SCHED_FIFO priority too, and its start
    // and exit (a participant made and torn down) would take the cores from the rig for tens of milliseconds,
    // unseen by the stall probe (seen: a DDS-deadline stop right after a `rehab rearm`). A child that should
    // be real-time says so (realtime(): chrt).
    sched_param ordinary{};
    sched_setscheduler(0, SCHED_OTHER, &ordinary);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    int err = 0;
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0) err = errno;
    if (err == 0 && getppid() != parent) _exit(127);  // the test died before prctl took effect
    const int fd = err == 0 ? open(log, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644) : -1;
    if (err == 0 && fd < 0) err = errno;
    if (err == 0 && (dup2(fd, 1) < 0 || dup2(fd, 2) < 0)) err = errno;
    if (err == 0) {
      execve(argv[0], argv, environ);
      err = errno;
    }
    [[maybe_unused]] const ssize_t n = write(report_fd, &err, sizeof err);
    _exit(127);
  }

  std::string name_;
  fs::path log_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

// Every thread's stack to stderr, for a test that hangs: each thread of this process is sent SIGUSR2, whose
// handler writes its backtrace (addresses; `addr2line -e BINARY` names them, symbols of shared libraries
// are named already). For diagnosis only, on the way to abort(): a thread stopped inside malloc may not
// answer, which delays nothing (each gets 100 ms).
inline void dump_thread_stacks() {
  void* warm[1];
  backtrace(warm, 1);  // loads the unwinder here, not inside a handler
  struct sigaction sa {};
  sa.sa_handler = [](int) {
    void* frames[64];
    const int n = backtrace(frames, 64);
    char head[64];
    const int len = std::snprintf(head, sizeof head, "--- thread %ld ---\n", static_cast<long>(gettid()));
    [[maybe_unused]] const ssize_t w = len > 0 ? write(2, head, static_cast<std::size_t>(len)) : 0;
    backtrace_symbols_fd(frames, n, 2);
  };
  sigemptyset(&sa.sa_mask);
  sigaction(SIGUSR2, &sa, nullptr);
  const pid_t self = gettid();
  std::error_code ec;
  for (const auto& task : fs::directory_iterator("/proc/self/task", ec)) {
    const pid_t tid = static_cast<pid_t>(std::strtol(task.path().filename().c_str(), nullptr, 10));
    if (tid <= 0 || tid == self) continue;
    syscall(SYS_tgkill, getpid(), tid, SIGUSR2);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

// Last resort for a test that hangs in spite of its bounded waits: kills every live child of the test
// process (LiveChildren: the ones registered with watch() and any other), prints every thread's stack, then
// aborts.
class Watchdog final {
 public:
  explicit Watchdog(std::chrono::seconds limit)
      : thread_([this, limit] {
          std::unique_lock<std::mutex> lock(mutex_);
          if (cv_.wait_for(lock, limit, [this] { return done_; })) return;
          LiveChildren::instance().kill_all();
          std::fprintf(stderr, "watchdog: test exceeded %lld s; children killed (%zu watched); the stacks:\n",
                       static_cast<long long>(limit.count()), watched_);
          dump_thread_stacks();
          std::abort();
        }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }
  // A child this watchdog is there for (a check that it is one of this process's live children; every live
  // child is killed when the watchdog fires).
  void watch(pid_t pid) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (LiveChildren::instance().live(pid)) ++watched_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::size_t watched_ = 0;
  std::thread thread_;
};

// The child processes of one test: logs in `dir`, every child watched by one watchdog, bounded waits that
// fail early (with every log) when a child exits meanwhile.
class ChildSet final {
 public:
  ChildSet(fs::path dir, std::chrono::seconds limit) : dir_(std::move(dir)), watchdog_(limit) {}

  Child& start(const std::string& name, std::vector<std::string> args) {
    children_.push_back(std::make_unique<Child>(name, std::move(args), dir_ / (name + ".log")));
    watchdog_.watch(children_.back()->pid());
    return *children_.back();
  }
  std::string logs() const {
    std::string s;
    for (const auto& c : children_) s += "--- " + c->name() + " ---\n" + c->log();
    return s;
  }
  bool wait_until(const std::function<bool()>& ready, std::chrono::milliseconds timeout,
                  const std::string& what) {
    const auto end = SteadyClock::now() + timeout;
    while (SteadyClock::now() < end) {
      if (ready()) return true;
      for (auto& c : children_)
        if (auto s = c->poll()) {
          ADD_FAILURE() << c->name() << " exited with " << *s << " while waiting for " << what << "\n"
                        << logs();
          return false;
        }
      std::this_thread::sleep_for(10ms);
    }
    ADD_FAILURE() << "timed out waiting for " << what << "\n" << logs();
    return false;
  }
  // The last child started has exited as it should: no longer a reason for wait_until to fail.
  void forget_last() { children_.pop_back(); }
  std::vector<std::unique_ptr<Child>>& all() { return children_; }

 private:
  fs::path dir_;
  Watchdog watchdog_;
  std::vector<std::unique_ptr<Child>> children_;
};

template <class Msg>
class Collector final {
 public:
  void add(Msg&& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    items_.push_back(std::move(m));
  }
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  std::vector<Msg> items() {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_;
  }

 private:
  std::mutex mutex_;
  std::vector<Msg> items_;
};

// `args` with real-time priority where the system grants it (root, as in CI): the components of the timing
// tests run as a rig computer should run them (docs/RELIABILITY.md), so that a 30 ms deadline is not lost to
// the scheduler. The policy is inherited: a `rehab launch` so started starts its nodes with it.
inline std::vector<std::string> realtime(std::vector<std::string> args) {
  static const bool granted = std::system("/usr/bin/chrt -f 10 /bin/true >/dev/null 2>&1") == 0;
  if (granted) args.insert(args.begin(), {"/usr/bin/chrt", "-f", "10"});
  return args;
}

inline std::string bandai(int i) {
  return std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_00" + std::to_string(i) +
         ".bvh";
}

// A trial as a component receives it from the sensor bridge: each angle over the wire in radians and back
// (deg_via_wire), so an offline replay of it is what the component computed, bit for bit.
inline Trial as_received(Trial t) {
  for (std::vector<double>& channel : t.angles_deg)
    for (double& a : channel) a = deg_via_wire(a);
  return t;
}

// A joint state read off the wire with its angles in degrees (the tests' limits are in degrees).
inline sensor_msgs::msg::JointState in_degrees(sensor_msgs::msg::JointState m) {
  for (double& p : m.position()) p = wire_to_deg(p);
  for (double& v : m.velocity()) v = wire_to_deg(v);
  return m;
}
// A safety message with the envelope's command in degrees (deg, deg/s, deg/s^2) instead of the wire's SI.
inline rehab_msgs::msg::ActuatorSafety in_degrees(rehab_msgs::msg::ActuatorSafety m) {
  for (auto* v : {&m.command_position(), &m.command_velocity(), &m.command_acceleration()})
    for (double& x : *v) x = wire_to_deg(x);
  return m;
}
inline std::vector<sensor_msgs::msg::JointState> in_degrees(std::vector<sensor_msgs::msg::JointState> ms) {
  for (auto& m : ms) m = in_degrees(std::move(m));
  return ms;
}

}  // namespace rehab::components::dds_test
