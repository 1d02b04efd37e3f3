// rehab-rig: any set of the rig's components in one process (docs/COMPONENTS.md "Composition").
//
//   rehab-rig --component sensor_bridge --component mapper --component actuator_bridge
//       --param mapper:model.file=out/model.yaml --param sensor_bridge:replay.file=walk.bvh
//
// Each component is the same library object its own process runs (<name>_component.hpp) on a Node of its
// own: its own DDS participant ("rehab/<name>"), lifecycle command reader, diagnostics, parameters (its
// params file, default components/config/<name>.params.yaml, or --params-file NAME=FILE; --param
// NAME:PARAM=VALUE) and node loop thread, so `rehab lifecycle`, `rehab topic`, bags and the console see
// the same nodes as with one process each. Between them, Fast DDS delivers intra-process (its default,
// INTRAPROCESS_FULL: a writer hands the sample to a reader of the same process in its write call, no
// transport), and a sample taken on a listener runs at once when the node's loop is idle
// (Node::run_or_post), so a sample goes sensor bridge -> mapper -> actuator bridge on one thread, without
// a wake-up per hop. DDS stays for everyone outside the process.
//
// The process takes SIGINT/SIGTERM once and asks every node to shut down (a second signal exits at once).
// A node that ends with an error (autostart failed: 2 bad input, 3 otherwise; a fault on its loop: 3)
// shuts the others down and the process exits with its code: a composed rig is one process, up or down,
// as the launch file expects of a process. A node finalized by a lifecycle shutdown command ends alone;
// the process exits 0 when the last one has.
#include <pthread.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "actuator_bridge_component.hpp"
#include "calibration_component.hpp"
#include "console_component.hpp"
#include "mapper_component.hpp"
#include "rehab/cli/usage.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/node.hpp"
#include "rehab/core/error.hpp"
#include "rehab/version.hpp"
#include "rig_plan.hpp"
#include "sensor_bridge_component.hpp"

namespace rehab::components {
namespace {

const std::vector<ComponentEntry>& known_components() {
  static const std::vector<ComponentEntry> entries = {sensor_bridge_component(), mapper_component(),
                                                      actuator_bridge_component(), calibration_component(),
                                                      console_component()};
  return entries;
}

const ComponentEntry& entry_of(const std::string& name) {
  for (const ComponentEntry& e : known_components())
    if (e.spec.name == name) return e;
  throw InputError("no component '" + name + "'");  // plan_rig checked it: not reached
}

sigset_t shutdown_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

struct RunningNode {
  std::string name;
  std::unique_ptr<Node> node;
  std::unique_ptr<Component> component;
  std::thread thread;
  int exit_code = 0;
};

int run_rig(const RigOptions& options, const std::string& qos_file) {
  std::vector<std::string> names;
  for (const ComponentEntry& e : known_components()) names.push_back(e.spec.name);
  const std::vector<PlannedNode> plan = plan_rig(options, names, REHAB_COMPONENTS_CONFIG_DIR);

  // Blocked before any thread exists (DDS's and the nodes' inherit the mask): taken by the loop below only.
  const sigset_t signals = shutdown_signals();
  if (pthread_sigmask(SIG_BLOCK, &signals, nullptr) != 0) throw std::runtime_error("cannot block signals");

  load_profiles(qos_file);
  std::vector<RunningNode> nodes;
  nodes.reserve(plan.size());
  // Destroyed in reverse order of creation (components before their nodes), whatever way this returns.
  struct DestroyInReverse {
    std::vector<RunningNode>& nodes;
    ~DestroyInReverse() {
      for (auto it = nodes.rbegin(); it != nodes.rend(); ++it) {
        if (it->thread.joinable()) it->thread.join();
        it->component.reset();
        it->node.reset();
      }
    }
  } destroy{nodes};
  for (const PlannedNode& p : plan) {
    const ComponentEntry& entry = entry_of(p.name);
    RunningNode r;
    r.name = p.name;
    Node::Options opt;
    // A mistake names the component it is in (its own program's messages name the parameter or file).
    try {
      Params params = node_params(entry.spec, p.command_line);
      opt = node_options(entry.spec, p.command_line, params);
      opt.handle_signals = false;
      r.node = std::make_unique<Node>(opt);
      r.component = entry.factory(*r.node, params);
      params.check_all_declared();
    } catch (const InputError& e) {
      throw InputError(p.name + ": " + e.what());
    } catch (const DdsError& e) {
      throw DdsError(p.name + ": " + e.what());
    }
    std::cerr << "rehab-rig: " << p.name << ": domain " << opt.domain_id << ", profile "
              << opt.participant_profile << describe(opt.participant_settings) << ", params "
              << p.command_line.params_file
              << (opt.autostart ? ", autostart" : ", waiting for lifecycle commands") << "\n";
    nodes.push_back(std::move(r));
  }

  std::mutex done_mutex;
  std::size_t running = nodes.size();
  int first_failure = 0;
  std::atomic<bool> stopping{false};
  const auto shutdown_all = [&](const std::string& reason) {
    for (RunningNode& n : nodes) n.node->request(Transition::kShutdown, reason);
  };
  pthread_t main_thread = pthread_self();
  for (RunningNode& n : nodes) {
    n.thread = std::thread([&, self = &n] {
      int rc = 3;
      try {
        rc = self->node->run(*self->component);
      } catch (const std::exception& e) {
        std::cerr << "rehab-rig: " << self->name << ": internal error: " << e.what() << "\n";
      }
      self->exit_code = rc;
      std::lock_guard<std::mutex> lock(done_mutex);
      if (rc != 0 && first_failure == 0) {
        first_failure = rc;
        std::cerr << "rehab-rig: " << self->name << " ended with exit code " << rc
                  << "; shutting the others down\n";
        shutdown_all(self->name + " failed");
      }
      if (--running == 0) {
        stopping = true;
        pthread_kill(main_thread, SIGTERM);  // wakes the signal loop below: every node has ended
      }
    });
  }
  int signals_taken = 0;
  for (;;) {
    int sig = 0;
    if (sigwait(&signals, &sig) != 0) continue;
    if (stopping) break;
    if (++signals_taken > 1) std::_Exit(128 + sig);  // a second signal while shutting down
    shutdown_all(sig == SIGINT ? "SIGINT" : "SIGTERM");
  }
  for (RunningNode& n : nodes) n.thread.join();
  return first_failure;
}

}  // namespace
}  // namespace rehab::components

int main(int argc, char** argv) {
  using namespace rehab::components;
  CLI::App app(
      "rehab-rig: any set of the rig's components (sensor_bridge, mapper, actuator_bridge, "
      "calibration, console) in one process, each its own node",
      "rehab-rig");
  RigOptions options;
  std::string qos_file = std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml";
  app.add_option("--component", options.components, "a component to run, in start order (repeatable)")
      ->required();
  app.add_option("--params-file", options.params_files,
                 "COMPONENT=FILE: the component's ROS 2-style params file (default "
                 "components/config/COMPONENT.params.yaml)");
  app.add_option("--param", options.params, "COMPONENT:NAME=VALUE: override a parameter (repeatable)");
  app.add_option("--domain", options.domain,
                 "DDS domain id of every node, 0-232 (default: ROS_DOMAIN_ID if set, else each one's "
                 "parameter dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--qos-profiles", qos_file, "Fast DDS XML profiles file")->capture_default_str();
  app.add_option("--secure", options.secure_dir,
                 "DDS-Security with the rig's keys in DIR, each node as its own identity");
  rehab::cli::add_version_flags(app, rehab::kSoftwareVersion);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rehab::cli::exit_on_parse_error(app, e, std::vector<std::string>(argv + 1, argv + argc));
  }
  try {
    return run_rig(options, qos_file);
  } catch (const rehab::InputError& e) {
    std::cerr << "rehab-rig: error: " << e.what() << "\n";
    return 2;
  } catch (const DdsError& e) {
    std::cerr << "rehab-rig: DDS error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "rehab-rig: internal error: " << e.what() << "\n";
    return 3;
  }
}
