// The component runtime: one process = one node = one DDS participant (docs/COMPONENTS.md).
//
//   class Mapper final : public rehab::components::Component { ... };   // hooks below
//   int main(int argc, char** argv) {
//     rehab::components::NodeSpec spec{"mapper", "online mapper: arm samples in, leg setpoints out", {...}};
//     return rehab::components::run_component<Mapper>(argc, argv, spec);  // or run_node with a factory
//   }
//
// run_node parses the command line (--params FILE, --param NAME=VALUE, --domain N, --qos-profiles FILE,
// --secure DIR and the component's own shortcut flags), loads the params file and the QoS profiles file,
// creates the participant, the lifecycle command reader and the diagnostics writer, builds the component
// (which reads its parameters in its constructor; an unknown parameter is an error), then runs the node's
// loop until it is finalized by a SHUTDOWN command, SIGINT or SIGTERM. The component's hooks run one at a
// time: on that one loop thread, or, for a sample handed over with Node::run_or_post, on the DDS listener
// thread while the loop thread is idle (under the same lock, so never beside a hook, a tick or another
// sample).
//
// Exit codes: 0 clean shutdown; 2 bad input (params, files, a model); 3 a DDS or internal error;
// CLI11's own codes (>= 100) for command-line syntax.
#pragma once

#include <signal.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "rehab/components/dds.hpp"
#include "rehab/components/lifecycle.hpp"
#include "rehab/components/params.hpp"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"

namespace rehab::components {

using Clock = std::chrono::steady_clock;

// What a component reports once a second on rt/diagnostics (one DiagnosticStatus per node).
struct Diagnosis {
  std::uint8_t level = 0;  // diagnostic_msgs OK=0, WARN=1, ERROR=2
  std::string message;
  std::vector<std::pair<std::string, std::string>> values;

  void add(const std::string& key, const std::string& value) { values.emplace_back(key, value); }
  void add(const std::string& key, std::uint64_t value) { add(key, std::to_string(value)); }
  // Raises the level (never lowers it) and appends the message.
  void raise(std::uint8_t new_level, const std::string& why);
};

// The hooks of a managed node. Each hook either succeeds or throws (InputError for a user's mistake, anything
// else for a fault); when it throws, it must leave the component as it was before the call, and the node
// stays in its state (the error is logged and shown on diagnostics). Shutdown calls, in order, on_deactivate
// (when active) and on_cleanup (when active or inactive) before on_shutdown.
class Component {
 public:
  virtual ~Component() = default;
  virtual void on_configure() {}
  virtual void on_activate() {}
  virtual void on_deactivate() {}
  virtual void on_cleanup() {}
  virtual void on_shutdown() {}
  // Called on the node's thread while active, first right after activation, then at the time it returned
  // last (Clock::time_point::max(): only when something else wakes the loop).
  virtual Clock::time_point on_tick(Clock::time_point now) {
    (void)now;
    return Clock::time_point::max();
  }
  virtual void diagnose(Diagnosis& d) { (void)d; }
  // A command on rt/rehab/lifecycle/command that is not a lifecycle transition (rehab_msgs
  // LifecycleCommand_Constants SESSION_*), on the node's thread. Return false when the component does not
  // take it (counted in commands_ignored). Diagnostics are published right after a command taken.
  virtual bool on_command(std::uint8_t command) {
    (void)command;
    return false;
  }
};

// A command-line shortcut for one parameter: `--speed 4` means `--param replay.speed=4`.
struct ParamFlag {
  std::string flag;   // "--speed"
  std::string param;  // "replay.speed"
  std::string help;
  bool is_switch = false;  // a flag without value that sets the parameter to true
};

struct NodeSpec {
  std::string name;     // node name: params file entry, lifecycle command target, diagnostics name
  std::string summary;  // one line for --help
  std::vector<ParamFlag> flags;
};

class Node;
using ComponentFactory = std::function<std::unique_ptr<Component>(Node&, Params&)>;

int run_node(int argc, char** argv, const NodeSpec& spec, const ComponentFactory& factory);

// A component as a library object: what its own process's main() passes to run_node, and what the one-process
// rig (rehab-rig) builds beside the others (each component's <name>_component.hpp returns one).
struct ComponentEntry {
  NodeSpec spec;
  ComponentFactory factory;
};

// What run_node makes of the parsed command line: the node's params (the params file, the shortcut flags,
// --secure, --param overrides, in that order) and its options (domain: --domain, else ROS_DOMAIN_ID unless
// --param dds.domain_id= is given, else the parameter). rehab-rig builds each of its nodes the same way.
struct NodeCommandLine {
  std::string params_file;
  std::vector<std::pair<std::string, std::string>> flag_values;  // parameter name, value (shortcut flags)
  std::vector<std::string> overrides;                            // NAME=VALUE
  // Where each override came from, as a mistake's message names it; past its end: "--param".
  std::vector<std::string> override_sources;
  int domain = -1;         // --domain; -1: not given
  std::string secure_dir;  // --secure; empty: not given
};
Params node_params(const NodeSpec& spec, const NodeCommandLine& cmd);

// A file of the components' config folder (components/config: params, QoS profiles, joint limits).
std::string config_path(const std::string& file_name);

// run_node for a component built from (Node&, Params&): each component's main() is this one call.
template <class ComponentType>
int run_component(int argc, char** argv, const NodeSpec& spec) {
  return run_node(argc, argv, spec, [](Node& n, Params& p) { return std::make_unique<ComponentType>(n, p); });
}

class Node final {
 public:
  struct Options {
    std::string name;
    int domain_id = 0;
    std::string participant_profile;
    ParticipantSettings
        participant_settings;  // dds.interfaces, dds.discovery_servers, dds.secure_dir, dds.identity
    bool autostart = false;
    double diagnostics_period_s = 1.0;
    // SIGINT/SIGTERM blocked in every thread and taken by the node's own signal thread (a shutdown request).
    // False in a process of several nodes (rehab-rig): the process takes them once and asks every node.
    bool handle_signals = true;
    // What the node's lines on stderr begin with; empty: its program's name (rehab-mapper). In a process of
    // several nodes of one name (rehab-clinic: a mapper per patient) it says which one.
    std::string log_name;
  };
  explicit Node(Options options);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  // Runs the loop until finalized and returns 0. With autostart, a configure or activate that fails shuts the
  // node down at once: 2 when the hook threw an InputError, 3 otherwise.
  int run(Component& component);

  // Queues work for the node's thread; safe from any thread (DDS listeners).
  void post(std::function<void()> work);
  // A DDS sample's handling, from its listener thread: run at once on that thread when the node's loop is
  // idle (waiting, queue empty) and running, under the lock the loop holds for everything it runs; queued
  // (post) otherwise, so work still runs in the order it came. What it saves is the loop thread's wake-up
  // per sample, the largest cost per sample on a virtual machine (docs/BENCHMARKS.md "Components").
  void run_or_post(std::function<void()> work);
  // Asks for a transition from the node's own thread or any other (queued).
  void request(Transition transition, const std::string& reason);

  // Publishes the node's status on rt/diagnostics now, not at the next period (a protective stop).
  void publish_status_now() { publish_diagnostics(); }

  Participant& participant() { return *participant_; }
  const std::string& name() const { return options_.name; }
  // What the node's and its component's lines on stderr begin with ("rehab-mapper").
  const std::string& log_name() const { return log_name_; }
  LifecycleState state() const { return lifecycle_.state(); }
  bool active() const { return lifecycle_.state() == LifecycleState::kActive; }

 private:
  void transition(Transition t, const std::string& reason);
  void on_command(const rehab_msgs::msg::LifecycleCommand& cmd);
  void publish_diagnostics();
  void signal_loop();
  void stop_signal_thread();

  Options options_;
  Lifecycle lifecycle_;
  Component* component_ = nullptr;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<
      Writer<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType>>
      diagnostics_;
  std::unique_ptr<Reader<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType>>
      commands_;

  std::mutex mutex_;  // queue_
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  // Held by the loop while it runs work, a tick or diagnostics, and by run_or_post while it runs a sample
  // inline: the component is never entered by two threads at once. running_: the loop is in run() (under
  // component_mutex_), so a sample may run inline.
  std::mutex component_mutex_;
  bool running_ = false;
  std::exception_ptr inline_failure_;  // thrown by a sample run inline, rethrown by the loop (under mutex_)

  Clock::time_point next_tick_ = Clock::time_point::max();
  std::string last_error_;
  bool last_error_is_input_ = false;
  std::uint64_t commands_received_ = 0;  // addressed to this node (or to every node)
  std::uint64_t commands_ignored_ = 0;
  std::string hostname_;
  std::string log_name_;

  std::thread signal_thread_;
  std::atomic<bool> stopping_{false};
  std::atomic<int> signals_{0};
};

Node::Options node_options(const NodeSpec& spec, const NodeCommandLine& cmd, Params& params);

// What a program of the component set (a component's own, rehab-rig, rehab-clinic) returns for `body`: its
// exit code; for what it threw, said on stderr as "<program>: error: ...", an InputError 2 (a user's
// mistake), a DdsError 3 ("DDS error"), anything else 3 ("internal error").
int exit_code_of(const std::string& program, const std::function<int()>& body);

// SIGINT and SIGTERM: what a node, or a process of several, takes as a request to shut down.
sigset_t shutdown_signals();

}  // namespace rehab::components
