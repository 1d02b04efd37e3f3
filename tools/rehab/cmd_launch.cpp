// `rehab launch FILE.yaml [--host NAME]`: starts a set of component processes (docs/CLI.md § rehab launch),
// like ros2 launch; with hosts, this computer's share of them (docs/DEPLOYMENT.md). Each child runs in a
// process group of its own (a terminal's Ctrl-C reaches only `rehab launch`, which forwards it once), with
// stdout and stderr on a pipe whose lines are printed prefixed with "[name] ". A respawning child (a
// discovery server) is started again one second after it exits. If `rehab launch` itself dies, even by
// SIGKILL, every child gets SIGTERM (PR_SET_PDEATHSIG).
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cmd_rig.hpp"
#include "commands.hpp"
#include "launch_file.hpp"
#include "rehab/core/error.hpp"

namespace rehab::cli {
namespace {

using SteadyClock = std::chrono::steady_clock;

// ---- signals: a self-pipe wakes the poll loop ------------------------------------------------------------

int g_signal_pipe[2] = {-1, -1};
volatile sig_atomic_t g_last_signal = 0;
void on_signal(int sig) {
  g_last_signal = sig;
  const char c = static_cast<char>(sig);
  [[maybe_unused]] const ssize_t n = write(g_signal_pipe[1], &c, 1);
}

struct Child {
  NodeEntry node;
  pid_t pid = -1;
  int out_fd = -1;  // read end of the child's stdout+stderr, -1 once closed
  std::string partial;
  bool running = false;
  int status = 0;  // waitpid status once exited
  SteadyClock::time_point respawn_at = SteadyClock::time_point::max();
};

constexpr std::chrono::seconds kRespawnDelay{1};

std::string describe(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + strsignal(WTERMSIG(status));
  return "stopped";
}

// In the forked child, before exec: only async-signal-safe calls. The child runs in a process group of its
// own, with default SIGINT/SIGTERM/SIGPIPE and nothing blocked, and gets SIGTERM when `rehab launch` dies,
// however it dies (kill -9 included): a component left running without its launcher would be supervised
// by nobody and respawned by nothing. An exec failure's errno goes back on `report_fd` (close-on-exec,
// so a successful exec closes it and the parent reads nothing).
[[noreturn]] void exec_child(char* const* argv, int out_fd, int report_fd, pid_t launcher) {
  setpgid(0, 0);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  for (const int sig : {SIGINT, SIGTERM, SIGPIPE}) sigaction(sig, &dfl, nullptr);
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  int err = 0;
  if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) err = errno;
  if (err == 0 && getppid() != launcher) _exit(0);  // the launcher died before prctl took effect
  if (err == 0 && (dup2(out_fd, 1) < 0 || dup2(out_fd, 2) < 0)) err = errno;
  if (err == 0) {
    execv(argv[0], argv);
    err = errno;
  }
  [[maybe_unused]] const ssize_t n = write(report_fd, &err, sizeof err);
  _exit(127);
}

void start(Child& c) {
  int fds[2], report[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  if (pipe2(report, O_CLOEXEC) != 0) {
    const int err = errno;
    close(fds[0]);
    close(fds[1]);
    throw std::runtime_error(std::string("pipe: ") + std::strerror(err));
  }
  std::vector<std::string> argv_s{c.node.executable};
  argv_s.insert(argv_s.end(), c.node.args.begin(), c.node.args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t launcher = getpid();
  c.pid = fork();
  if (c.pid == 0) exec_child(argv.data(), fds[1], report[1], launcher);
  const int fork_errno = errno;
  close(fds[1]);
  close(report[1]);
  int rc = c.pid < 0 ? fork_errno : 0;
  if (c.pid > 0) {
    int child_errno = 0;
    ssize_t n;
    while ((n = read(report[0], &child_errno, sizeof child_errno)) < 0 && errno == EINTR) {
    }
    if (n == static_cast<ssize_t>(sizeof child_errno)) {
      rc = child_errno;
      int status;
      while (waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
      }
    }
  }
  close(report[0]);
  if (rc != 0) {
    close(fds[0]);
    throw std::runtime_error("cannot start " + c.node.name + " (" + c.node.executable +
                             "): " + std::strerror(rc));
  }
  c.out_fd = fds[0];
  c.running = true;
  std::cout << "[launch] " << c.node.name << " started (pid " << c.pid << ")\n" << std::flush;
}

void print_lines(Child& c, bool flush_partial) {
  std::size_t at;
  while ((at = c.partial.find('\n')) != std::string::npos) {
    std::cout << "[" << c.node.name << "] " << c.partial.substr(0, at) << "\n";
    c.partial.erase(0, at + 1);
  }
  if (flush_partial && !c.partial.empty()) {
    std::cout << "[" << c.node.name << "] " << c.partial << "\n";
    c.partial.clear();
  }
  std::cout.flush();
}

void read_output(Child& c) {
  char buf[4096];
  const ssize_t n = read(c.out_fd, buf, sizeof buf);
  if (n > 0) {
    c.partial.append(buf, static_cast<std::size_t>(n));
    print_lines(c, false);
  } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
    close(c.out_fd);
    c.out_fd = -1;
    print_lines(c, true);
  }
}

// Reads what is buffered without blocking, then closes: a grandchild may keep the pipe open.
void drain_output(Child& c) {
  if (c.out_fd < 0) return;
  fcntl(c.out_fd, F_SETFL, fcntl(c.out_fd, F_GETFL) | O_NONBLOCK);
  char buf[4096];
  ssize_t n;
  while ((n = read(c.out_fd, buf, sizeof buf)) > 0) c.partial.append(buf, static_cast<std::size_t>(n));
  close(c.out_fd);
  c.out_fd = -1;
  print_lines(c, true);
}

int run_launch(const std::vector<NodeEntry>& nodes, double grace_s) {
  if (pipe2(g_signal_pipe, O_CLOEXEC | O_NONBLOCK) != 0)
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  struct sigaction sa {
  }, old_int{}, old_term{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);

  std::vector<Child> children(nodes.size());
  std::optional<std::string> failure;  // the first child that died unexpectedly
  bool stopping = false;               // signals forwarded / the rest told to stop
  int signals_seen = 0;
  SteadyClock::time_point kill_at = SteadyClock::time_point::max();
  auto stop_all = [&](int sig) {
    for (Child& c : children)
      if (c.running) kill(-c.pid, sig);  // its process group
  };
  auto begin_stop = [&](int sig) {
    stopping = true;
    stop_all(sig);
    kill_at = SteadyClock::now() +
              std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(grace_s));
  };

  try {
    for (std::size_t i = 0; i < children.size(); ++i) {
      children[i].node = nodes[i];
      start(children[i]);
    }
  } catch (const std::exception& e) {
    failure = e.what();
    begin_stop(SIGTERM);
  }

  for (;;) {
    std::vector<pollfd> fds{{g_signal_pipe[0], POLLIN, 0}};
    std::vector<Child*> owners{nullptr};
    for (Child& c : children)
      if (c.out_fd >= 0) {
        fds.push_back({c.out_fd, POLLIN, 0});
        owners.push_back(&c);
      }
    const int n = poll(fds.data(), static_cast<nfds_t>(fds.size()), 100);
    if (n > 0) {
      if (fds[0].revents & POLLIN) {
        char buf[16];
        while (read(g_signal_pipe[0], buf, sizeof buf) > 0) ++signals_seen;
        if (signals_seen == 1 || !stopping) {
          std::cout << "[launch] " << strsignal(g_last_signal) << ": stopping every node\n" << std::flush;
          begin_stop(g_last_signal);
        } else {
          std::cout << "[launch] second signal: killing every node\n" << std::flush;
          stop_all(SIGKILL);
        }
      }
      for (std::size_t k = 1; k < fds.size(); ++k)
        if (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) read_output(*owners[k]);
    }
    for (Child& c : children) {
      if (!c.running) continue;
      int status = 0;
      if (waitpid(c.pid, &status, WNOHANG) != c.pid) continue;
      c.running = false;
      c.status = status;
      drain_output(c);  // the rest of its output first (not waiting for what it left running)
      const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      const bool told =
          stopping && WIFSIGNALED(status) && (WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGTERM);
      std::cout << "[launch] " << c.node.name << " " << describe(status) << "\n" << std::flush;
      if (c.node.respawn && !stopping) {
        std::cout << "[launch] " << c.node.name << " respawns in " << kRespawnDelay.count() << " s\n"
                  << std::flush;
        c.respawn_at = SteadyClock::now() + kRespawnDelay;
        continue;
      }
      if (!clean && !told && !failure) {
        failure = c.node.name + " " + describe(status);
        if (!stopping) {
          std::cout << "[launch] stopping the other nodes\n" << std::flush;
          begin_stop(SIGTERM);
        }
      }
    }
    for (Child& c : children) {
      if (c.running || SteadyClock::now() < c.respawn_at) continue;
      c.respawn_at = SteadyClock::time_point::max();
      if (stopping) continue;
      try {
        start(c);
      } catch (const std::exception& e) {
        std::cout << "[launch] " << e.what() << "; trying again in " << kRespawnDelay.count() << " s\n";
        c.respawn_at = SteadyClock::now() + kRespawnDelay;
      }
    }
    bool any_running = false;
    for (const Child& c : children)
      any_running = any_running || c.running || (!stopping && c.respawn_at != SteadyClock::time_point::max());
    if (!any_running) break;
    if (SteadyClock::now() >= kill_at) {
      std::cout << "[launch] grace period over: killing the nodes still running\n" << std::flush;
      for (Child& c : children)
        if (c.running && !failure)
          failure = c.node.name + " did not stop within " + std::to_string(grace_s) + " s";
      stop_all(SIGKILL);
      kill_at = SteadyClock::time_point::max();
    }
  }
  for (Child& c : children)
    if (c.out_fd >= 0) close(c.out_fd);
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  close(g_signal_pipe[0]);
  close(g_signal_pipe[1]);
  if (failure) {
    std::cerr << "rehab launch: " << *failure << "\n";
    return 1;
  }
  return 0;
}

// A host's share started on another computer would find no interface for its allow-list and server: said
// before anything starts.
void check_this_is(const LaunchFile& file, const std::string& host, const std::string& path) {
  const std::set<std::string> mine = local_ipv4_addresses();
  for (const HostEntry& h : file.hosts) {
    if (h.name != host) continue;
    for (const std::string& a : {h.address, h.interface})
      if (a != "any" && !mine.count(a))
        throw InputError(path + ": --host " + host + ": " + a +
                         " is not an address of this computer (is this " + host +
                         "? `ip -4 addr` lists them)");
  }
}

void print_command_lines(const std::vector<NodeEntry>& nodes) {
  for (const NodeEntry& n : nodes) {
    std::cout << (n.host.empty() ? "" : n.host + "/") << n.name << ": " << n.executable;
    for (const std::string& a : n.args) std::cout << " " << a;
    std::cout << "\n";
  }
}

}  // namespace

void add_launch_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("launch", "Start a set of components from a launch file (as ros2 launch)");
  auto file = std::make_shared<std::string>();
  auto domain = std::make_shared<int>(-1);
  auto grace = std::make_shared<double>(10.0);
  auto check = std::make_shared<bool>(false);
  auto host = std::make_shared<std::string>();
  cmd->add_option("file", *file, "launch file (.yaml, docs/CLI.md)")->required();
  cmd->add_option("--domain", *domain, "DDS domain id for every node (wins over the file's 'domain')")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--grace", *grace, "seconds the nodes get to stop before they are killed")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  cmd->add_option("--host", *host,
                  "start the nodes of this host of the file's hosts (this computer's share)");
  cmd->add_flag(
      "--check", *check,
      "only check the whole launch file (every host, node, params file) and print the command lines");
  auto secure = std::make_shared<std::string>();
  cmd->add_option("--secure", *secure,
                  "DDS-Security for every node with the rig's keys in DIR (passed on as --secure DIR)");
  cmd->callback([=] {
    LaunchFile parsed = parse_launch_file(*file, *domain >= 0 ? std::optional<int>(*domain) : std::nullopt);
    if (!secure->empty()) {
      if (!std::filesystem::is_directory(*secure))
        throw InputError("rehab launch --secure: " + *secure +
                         " is not a directory (rehab keys init makes it)");
      for (NodeEntry& n : parsed.nodes) n.args.insert(n.args.end(), {"--secure", *secure});
    }
    const std::optional<std::string> chosen =
        host->empty() ? std::nullopt : std::optional<std::string>(*host);
    if (*check) {
      // The whole file was checked by parsing it; --host only narrows what is printed.
      print_command_lines(chosen ? nodes_of_host(parsed, chosen, *file) : parsed.nodes);
      return;
    }
    const std::vector<NodeEntry> nodes = nodes_of_host(parsed, chosen, *file);
    if (chosen) check_this_is(parsed, *chosen, *file);
    const int rc = run_launch(nodes, *grace);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

void add_rig_commands(CLI::App& app) {
#ifdef REHAB_HAVE_DDS
  add_topic_command(app);
  add_lifecycle_command(app);
  add_bag_commands(app);
  add_safety_commands(app);
  add_keys_command(app);
  add_discovery_server_command(app);
#endif
  add_launch_command(app);
}

}  // namespace rehab::cli
