#include "node_set.hpp"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "rehab/components/dds.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

struct RunningNode {
  std::string label;
  std::unique_ptr<Node> node;
  std::unique_ptr<Component> component;
  std::thread thread;
};

}  // namespace

int run_node_set(const std::string& program, const std::vector<NodeToStart>& to_start,
                 OnNodeFailure on_failure, const std::string& qos_file) {
  // Blocked before any thread exists (DDS's and the nodes' inherit the mask): taken by the loop below only.
  const sigset_t signals = shutdown_signals();
  if (pthread_sigmask(SIG_BLOCK, &signals, nullptr) != 0) throw std::runtime_error("cannot block signals");
  load_profiles(qos_file);

  std::vector<RunningNode> nodes;
  nodes.reserve(to_start.size());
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
  for (const NodeToStart& s : to_start) {
    RunningNode r;
    r.label = s.label;
    Node::Options opt;
    // A mistake names the node it is in (the component's own messages name the parameter or file).
    try {
      Params params = node_params(s.entry.spec, s.command_line);
      opt = node_options(s.entry.spec, s.command_line, params);
      opt.handle_signals = false;
      opt.log_name = s.log_name;
      r.node = std::make_unique<Node>(opt);
      r.component = s.entry.factory(*r.node, params);
      params.check_all_declared();
    } catch (const InputError& e) {
      throw InputError(s.label + ": " + e.what());
    } catch (const DdsError& e) {
      throw DdsError(s.label + ": " + e.what());
    }
    std::cerr << program << ": " << s.label << ": domain " << opt.domain_id << ", profile "
              << opt.participant_profile << describe(opt.participant_settings) << ", params "
              << s.command_line.params_file
              << (opt.autostart ? ", autostart" : ", waiting for lifecycle commands") << "\n";
    nodes.push_back(std::move(r));
  }

  // Under done_mutex: which nodes still exist, the count, the first failure.
  std::mutex done_mutex;
  std::size_t running = nodes.size();
  int first_failure = 0;
  std::atomic<bool> stopping{false};
  const auto shutdown_all = [&](const std::string& reason) {  // with done_mutex held
    for (RunningNode& n : nodes)
      if (n.node) n.node->request(Transition::kShutdown, reason);
  };
  pthread_t main_thread = pthread_self();
  for (RunningNode& n : nodes) {
    n.thread = std::thread([&, self = &n] {
      int rc = 3;
      try {
        rc = self->node->run(*self->component);
      } catch (const std::exception& e) {
        std::cerr << program << ": " << self->label << ": internal error: " << e.what() << "\n";
      }
      std::lock_guard<std::mutex> lock(done_mutex);
      // Gone at once, whether it shut down or failed (a run that threw left its component as it was): its
      // participant leaves the domain, as a process of its own would, and nothing of it lingers beside the
      // nodes that run on.
      self->component.reset();
      self->node.reset();
      if (rc != 0) {
        if (on_failure == OnNodeFailure::kOthersRunOn) {
          std::cerr << program << ": " << self->label << " ended with exit code " << rc
                    << "; the others run on\n";
        } else if (first_failure == 0) {
          std::cerr << program << ": " << self->label << " ended with exit code " << rc
                    << "; shutting the others down\n";
          shutdown_all(self->label + " failed");
        }
        if (first_failure == 0) first_failure = rc;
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
    std::lock_guard<std::mutex> lock(done_mutex);
    shutdown_all(sig == SIGINT ? "SIGINT" : "SIGTERM");
  }
  for (RunningNode& n : nodes) n.thread.join();
  return first_failure;
}

}  // namespace rehab::components
