// Three rig hosts in network namespaces for the multi-host tests (label netns, docs/DEPLOYMENT.md): sensor,
// control and actuator, each with one veth link `eth0` (10.213.0.1, .2, .3/24) to a bridge inside a fourth
// namespace, the switch. Nothing is created in the root namespace. Namespaces and links are named rr-mh-*;
// stale ones of a killed run are swept at the start, and everything is deleted again by the destructor, by
// a SIGABRT (the harness watchdog) and at exit.
//
//   RigNetwork net(/*multicast=*/true);
//   std::vector<std::string> cmd = net.exec("control", {kBin + "/rehab", "launch", file, "--host",
//   "control"}); net.set_link("control", false);                 // the control host's cable pulled
//   RigNetwork::Inside sensor(net, "sensor");       // this thread's sockets are the sensor host's from here
#pragma once

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace rehab::components::dds_test {

struct NetHost {
  const char* name;
  const char* address;
};
inline constexpr std::array<NetHost, 3> kNetHosts{
    {{"sensor", "10.213.0.1"}, {"control", "10.213.0.2"}, {"actuator", "10.213.0.3"}}};

// Kills every process left in an rr-mh-* namespace (all started by these tests) and deletes the namespaces
// (with them their veth links and the bridge).
inline void sweep_rig_namespaces() {
  [[maybe_unused]] const int rc = std::system(
      "for ns in $(ip netns list 2>/dev/null | awk '/^rr-mh-/{print $1}'); do "
      "  pids=$(ip netns pids $ns 2>/dev/null); [ -n \"$pids\" ] && kill -9 $pids 2>/dev/null; "
      "  ip netns del $ns 2>/dev/null; done; true");
}

class RigNetwork final {
 public:
  // `multicast` false: the hosts' links carry no multicast at all (interface flag off, no route), as on a
  // network whose switches drop it.
  // `lossy_control_link`: the control host's cable does not end at the bridge but at a forwarder the test
  // runs (lossy_cable_ends(): rehab-test-lossy-link between rr-mh-control and rr-mh-ctl-b, whose peer
  // rr-mh-ctl-a is the bridge port), for a kernel without tc netem.
  explicit RigNetwork(bool multicast, bool lossy_control_link = false) {
    sweep_rig_namespaces();
    static bool handlers = false;
    if (!handlers) {
      handlers = true;
      std::atexit(sweep_rig_namespaces);
      std::signal(SIGABRT, [](int) {
        sweep_rig_namespaces();
        std::_Exit(134);
      });
    }
    run("ip netns add rr-mh-switch");
    run("ip -n rr-mh-switch link add rr-mh-bridge type bridge");
    run("ip -n rr-mh-switch link set rr-mh-bridge up");
    for (const NetHost& h : kNetHosts) {
      const std::string ns = "rr-mh-" + std::string(h.name);
      run("ip netns add " + ns);
      run("ip -n " + ns + " link set lo up");
      // The switch side of the host's cable is named after the host: rr-mh-control etc.
      run("ip -n rr-mh-switch link add " + ns + " type veth peer name eth0 netns " + ns);
      if (lossy_control_link && std::string(h.name) == "control") {
        run("ip -n rr-mh-switch link add rr-mh-ctl-a type veth peer name rr-mh-ctl-b");
        run("ip -n rr-mh-switch link set rr-mh-ctl-a master rr-mh-bridge up");
        run("ip -n rr-mh-switch link set rr-mh-ctl-b up");
        run("ip -n rr-mh-switch link set " + ns + " up");
      } else {
        run("ip -n rr-mh-switch link set " + ns + " master rr-mh-bridge up");
      }
      run("ip -n " + ns + " addr add " + h.address + "/24 dev eth0");
      run("ip -n " + ns + " link set eth0 up");
      if (multicast)
        run("ip -n " + ns + " route add 224.0.0.0/4 dev eth0");
      else
        run("ip -n " + ns + " link set eth0 multicast off");
    }
  }
  ~RigNetwork() { sweep_rig_namespaces(); }
  RigNetwork(const RigNetwork&) = delete;
  RigNetwork& operator=(const RigNetwork&) = delete;

  // `args` run on `host`.
  static std::vector<std::string> exec(const std::string& host, std::vector<std::string> args) {
    args.insert(args.begin(), {"/usr/sbin/ip", "netns", "exec", "rr-mh-" + host});
    return args;
  }
  // The host's cable at the switch: up or down.
  static void set_link(const std::string& host, bool up) {
    run("ip -n rr-mh-switch link set rr-mh-" + host + (up ? " up" : " down"));
  }
  // A command's exit status (no throw): for probes such as whether the kernel has netem.
  static int try_run(const std::string& command) {
    return std::system((command + " >/dev/null 2>&1").c_str());
  }
  static void run(const std::string& command) {
    if (try_run(command) != 0) throw std::runtime_error("netns set-up failed: " + command);
  }

  // For its lifetime this thread is on `host`: sockets it (and the threads it starts) creates are the host's.
  class Inside final {
   public:
    Inside(const RigNetwork&, const std::string& host) : root_(open("/proc/self/ns/net", O_RDONLY)) {
      const int ns = open(("/run/netns/rr-mh-" + host).c_str(), O_RDONLY);
      if (root_ < 0 || ns < 0 || setns(ns, CLONE_NEWNET) != 0)
        throw std::runtime_error("cannot enter the network namespace of " + host);
      close(ns);
    }
    ~Inside() {
      if (setns(root_, CLONE_NEWNET) != 0) std::perror("setns back to the root network namespace");
      close(root_);
    }
    Inside(const Inside&) = delete;
    Inside& operator=(const Inside&) = delete;

   private:
    int root_;
  };
};

}  // namespace rehab::components::dds_test
