// `rehab lifecycle set|get`: drive and watch the components' lifecycle from a shell (docs/CLI.md), like
// `ros2 lifecycle`. Commands go on rt/rehab/lifecycle/command; a node's state and values are read from its
// status on rt/diagnostics ("rehab/<node>"), which every component publishes once a second.
//
//   rehab lifecycle set calibration session_start --domain 7
//   rehab lifecycle set calibration session_stop --domain 7 --expect sessions_fitted=1 --timeout 60
//   rehab lifecycle get mapper --domain 7 --expect state=active
#include <algorithm>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cmd_rig.hpp"
#include "dds_cli.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "rehab/components/dds.hpp"
#include "rehab/components/lifecycle.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/topics.hpp"
#include "rehab/core/error.hpp"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"

namespace rehab::cli {
namespace {

namespace rc = rehab::components;
namespace Cmd = rehab_msgs::msg::LifecycleCommand_Constants;

constexpr const char* kTool = "rehab lifecycle";

// Command names: the lifecycle transitions, then the session commands (rc::lifecycle_command_id).
const char* kCommandNames = rc::kLifecycleCommandNames;

// KEY=VALUE: a value a node reports on diagnostics ("state" is its lifecycle state).
struct Expectation {
  std::string key;
  std::string value;
};

Expectation parse_expectation(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--expect: '" + text + "' is not KEY=VALUE (e.g. state=active)");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

// The latest diagnostics values of every node, by node name.
class NodeStatuses final {
 public:
  explicit NodeStatuses(rc::Participant& participant)
      : reader_(participant, rc::topics::kDiagnostics,
                [this](diagnostic_msgs::msg::DiagnosticArray&& m) { take(m); }) {}

  std::optional<std::map<std::string, std::string>> of(const std::string& node) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = latest_.find(node);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }
  std::vector<std::string> names() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> out;
    for (const auto& [name, values] : latest_) out.push_back(name);
    return out;
  }
  std::size_t nodes_seen() {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_.size();
  }

 private:
  void take(const diagnostic_msgs::msg::DiagnosticArray& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& status : m.status()) {
      const std::string prefix = "rehab/";
      if (status.name().rfind(prefix, 0) != 0) continue;  // not one of the rig's nodes
      auto& values = latest_[status.name().substr(prefix.size())];
      values.clear();
      values["message"] = status.message();
      values["level"] = std::to_string(static_cast<int>(status.level()));
      for (const auto& kv : status.values()) values[kv.key()] = kv.value();
    }
  }

  std::mutex mutex_;
  std::map<std::string, std::map<std::string, std::string>> latest_;
  rc::Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> reader_;
};

void print_values(const std::string& node, const std::map<std::string, std::string>& values) {
  const auto state = values.find("state");
  std::cout << node << ": " << (state == values.end() ? "?" : state->second) << "\n";
  for (const auto& [k, v] : values)
    if (k != "state") std::cout << "  " << k << ": " << v << "\n";
}

// The node's count of the commands addressed to it (0 before it reported one).
std::uint64_t commands_received(const std::map<std::string, std::string>& values) {
  const auto it = values.find("commands_received");
  return it == values.end() ? 0 : std::strtoull(it->second.c_str(), nullptr, 10);
}

// Waits until `node` reports `e` (or, without one, until it reports at all). False at the deadline or Ctrl-C,
// after saying what was seen last. With `after`, only a status whose commands_received is above it counts
// (one published after our command).
bool wait_for_status(NodeStatuses& statuses, const std::string& node, const std::optional<Expectation>& e,
                     double timeout_s, const StopOnSignal& stop,
                     std::optional<std::uint64_t> after = std::nullopt) {
  const auto end = deadline(timeout_s);
  while (!stop.stopped()) {
    const auto values = statuses.of(node);
    const bool current = values && (!after || commands_received(*values) > *after);
    if (current && (!e || (values->count(e->key) && values->at(e->key) == e->value))) {
      print_values(node, *values);
      return true;
    }
    if (SteadyClock::now() >= end) {
      std::cerr << kTool << ": node '" << node << "' ";
      if (!values || !e) {
        std::cerr << "not seen on rt/diagnostics within " << timeout_s
                  << " s (is it running on this domain?)\n";
      } else {
        const auto it = values->find(e->key);
        std::cerr << "did not report " << e->key << "=" << e->value << " within " << timeout_s
                  << " s (last: " << (it == values->end() ? "no such value" : e->key + "=" + it->second)
                  << ")\n";
      }
      return false;
    }
    sleep_a_bit();
  }
  std::cerr << kTool << ": interrupted\n";
  return false;
}

struct SetOptions {
  DdsOptions dds;
  std::string node;
  std::string command;
  std::string expect;
  double timeout_s = 10;
};

// A node seen only after the broadcast went out never got it (commands are volatile). For `all`, the tool
// keeps watching for kLateJoinerWatch_s after the confirmations (longer than a diagnostics period, so a node
// that is up shows) and sends a lifecycle transition again, addressed, to each node that appears, then
// waits for that node's confirmation too. A session command is not sent twice (a second session_start is
// not harmless): a late joiner is reported and the call fails.
constexpr double kLateJoinerWatch_s = 1.5;

template <class CommandWriter>
bool confirm_late_joiners(const SetOptions& o, std::uint8_t id, NodeStatuses& statuses, CommandWriter& writer,
                          std::map<std::string, std::uint64_t>& confirmed, const StopOnSignal& stop) {
  const bool transition = rc::transition_from_id(id).has_value();
  std::map<std::string, std::uint64_t> pending;  // late joiner -> commands_received when first seen
  const auto watch_end = deadline(kLateJoinerWatch_s);
  const auto end = deadline(kLateJoinerWatch_s + o.timeout_s);
  while (!stop.stopped()) {
    for (const std::string& node : statuses.names()) {
      if (confirmed.count(node) || pending.count(node)) continue;
      if (!transition) {
        std::cerr << kTool << ": node '" << node << "' appeared after " << o.command
                  << " was sent and did not get it (a session command is not sent twice)\n";
        return false;
      }
      const auto first = *statuses.of(node);
      // Already finalized: its command reader had matched before its first status arrived, so the broadcast
      // did reach it (seen as "late" only), and a finalized node takes nothing more.
      if (const auto state = first.find("state"); state != first.end() && state->second == "finalized") {
        confirmed[node] = commands_received(first);
        continue;
      }
      pending[node] = commands_received(first);
      rehab_msgs::msg::LifecycleCommand cmd;
      cmd.node(node);
      cmd.transition(id);
      if (!writer.write(cmd) || !writer.wait_for_acknowledgments(std::max(1.0, o.timeout_s))) {
        std::cerr << kTool << ": the command to late node '" << node << "' was not acknowledged\n";
        return false;
      }
      std::cerr << kTool << ": node '" << node << "' appeared after the broadcast; sent it " << o.command
                << "\n";
    }
    for (auto it = pending.begin(); it != pending.end();) {
      if (commands_received(*statuses.of(it->first)) > it->second) {
        confirmed[it->first] = it->second;
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    const auto now = SteadyClock::now();
    if (pending.empty() && now >= watch_end) return true;
    if (now >= end) {
      for (const auto& [node, count] : pending)
        std::cerr << kTool << ": node '" << node << "' did not confirm the command within " << o.timeout_s
                  << " s (its commands_received stayed " << count << ")\n";
      return false;
    }
    sleep_a_bit();
  }
  return false;
}

// Sends the command once the target is seen and every node seen has matched the command writer (a volatile
// command reaches only readers matched when it is written), waits for the acknowledgments, then for each
// addressed node to confirm it on diagnostics (its commands_received count goes up: a reader of another
// tool could have acknowledged in its place). --expect is checked on statuses after that confirmation only,
// so a value left from an earlier session does not count.
bool run_set(const SetOptions& o) {
  const std::uint8_t id = *rc::lifecycle_command_id(o.command);  // checked before
  const std::optional<Expectation> expect =
      o.expect.empty() ? std::nullopt : std::optional<Expectation>(parse_expectation(o.expect));
  const bool everyone = o.node == "all";

  rc::load_profiles(o.dds.qos_profiles);
  StopOnSignal stop;
  rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(), "rehab/lifecycle");
  NodeStatuses statuses(participant);
  rc::Writer<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType> writer(
      participant, rc::topics::kLifecycleCommand);

  auto end = deadline(o.timeout_s);
  auto ready = [&] {
    const std::size_t seen = statuses.nodes_seen();
    const bool target_seen = everyone ? seen > 0 : statuses.of(o.node).has_value();
    return target_seen && writer.matched() >= static_cast<int>(seen);
  };
  while (!ready()) {
    if (stop.stopped()) return false;
    if (SteadyClock::now() >= end) {
      std::cerr << kTool << ": "
                << (everyone ? std::string("no node of the rig") : "node '" + o.node + "' not")
                << " seen on domain " << o.dds.domain << " within " << o.timeout_s
                << " s; command not sent\n";
      return false;
    }
    sleep_a_bit();
  }
  std::map<std::string, std::uint64_t> before;  // addressed node -> commands_received before the command
  for (const std::string& node : everyone ? statuses.names() : std::vector<std::string>{o.node})
    before[node] = commands_received(*statuses.of(node));

  rehab_msgs::msg::LifecycleCommand cmd;
  cmd.node(everyone ? "" : o.node);
  cmd.transition(id);
  if (!writer.write(cmd)) {
    std::cerr << kTool << ": the command could not be written\n";
    return false;
  }
  if (!writer.wait_for_acknowledgments(std::max(1.0, o.timeout_s))) {
    std::cerr << kTool << ": the command was not acknowledged by every node within " << o.timeout_s << " s\n";
    return false;
  }
  end = deadline(o.timeout_s);
  for (const auto& [node, count] : before) {
    while (commands_received(*statuses.of(node)) <= count) {
      if (stop.stopped()) return false;
      if (SteadyClock::now() >= end) {
        std::cerr << kTool << ": node '" << node << "' did not confirm the command within " << o.timeout_s
                  << " s (its commands_received stayed " << count << ")\n";
        return false;
      }
      sleep_a_bit();
    }
  }
  if (everyone && !confirm_late_joiners(o, id, statuses, writer, before, stop)) return false;
  std::cout << "sent " << o.command << " to " << (everyone ? "every node" : "'" + o.node + "'") << "\n";
  if (!expect) return true;
  return wait_for_status(statuses, o.node, expect, o.timeout_s, stop, before.at(o.node));
}

struct GetOptions {
  DdsOptions dds;
  std::string node;
  std::string expect;
  double timeout_s = 5;
};

bool run_get(const GetOptions& o) {
  const std::optional<Expectation> expect =
      o.expect.empty() ? std::nullopt : std::optional<Expectation>(parse_expectation(o.expect));
  rc::load_profiles(o.dds.qos_profiles);
  StopOnSignal stop;
  rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(), "rehab/lifecycle");
  NodeStatuses statuses(participant);
  return wait_for_status(statuses, o.node, expect, o.timeout_s, stop);
}

void add_timeout(CLI::App& cmd, double& timeout_s, const std::string& what) {
  cmd.add_option("--timeout", timeout_s, what)->capture_default_str()->check(CLI::Range(0.1, 3600.0));
}

}  // namespace

void add_lifecycle_command(CLI::App& app) {
  auto* lifecycle =
      app.add_subcommand("lifecycle", "Lifecycle and session commands to the components; their state");
  lifecycle->require_subcommand(1);

  auto* set = lifecycle->add_subcommand("set", "Send a lifecycle transition or session command to a node");
  auto so = std::make_shared<SetOptions>();
  so->dds.add_to(*set);
  set->add_option("node", so->node, "node name (sensor_bridge, mapper, calibration, ...) or 'all'")
      ->required();
  set->add_option("command", so->command, std::string("one of: ") + kCommandNames)->required();
  set->add_option("--expect", so->expect, "then wait until the node reports KEY=VALUE on diagnostics");
  add_timeout(*set, so->timeout_s, "seconds for each wait: the node, the acknowledgment, --expect");
  set->callback([so] {
    // Every input checked before anything is sent (exit 2).
    if (!rc::lifecycle_command_id(so->command))
      throw InputError("command: '" + so->command + "' is not one of: " + kCommandNames);
    if (!so->expect.empty()) parse_expectation(so->expect);
    if (!so->expect.empty() && so->node == "all") throw InputError("--expect needs one node, not 'all'");
    bool ok = false;
    with_dds_errors(kTool, [&] { ok = run_set(*so); });
    if (!ok) throw CLI::RuntimeError(1);
  });

  auto* get = lifecycle->add_subcommand("get", "Print a node's state and diagnostics values");
  auto go = std::make_shared<GetOptions>();
  go->dds.add_to(*get);
  get->add_option("node", go->node, "node name")->required();
  get->add_option("--expect", go->expect, "wait until the node reports KEY=VALUE (e.g. state=active)");
  add_timeout(*get, go->timeout_s, "seconds to wait for the node (and --expect)");
  get->callback([go] {
    if (!go->expect.empty()) parse_expectation(go->expect);
    bool ok = false;
    with_dds_errors(kTool, [&] { ok = run_get(*go); });
    if (!ok) throw CLI::RuntimeError(1);
  });
}

}  // namespace rehab::cli
