#include "rehab/components/node.hpp"

#include <pthread.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <iostream>

#include "rehab/cli/usage.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/core/error.hpp"
#include "rehab/version.hpp"

#ifndef REHAB_COMPONENTS_CONFIG_DIR
#error "REHAB_COMPONENTS_CONFIG_DIR must be defined (components/config)"
#endif

namespace rehab::components {

void Diagnosis::raise(std::uint8_t new_level, const std::string& why) {
  if (new_level > level) level = new_level;
  message += (message.empty() ? "" : "; ") + why;
}

namespace {

std::string program_name(const std::string& node) {
  std::string p = "rehab-" + node;
  for (char& c : p)
    if (c == '_') c = '-';
  return p;
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

sigset_t shutdown_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

int exit_code_of(const std::string& program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return 2;
  } catch (const DdsError& e) {
    std::cerr << program << ": DDS error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << program << ": internal error: " << e.what() << "\n";
    return 3;
  }
}

Node::Node(Options options)
    : options_(std::move(options)),
      hostname_(host_name()),
      log_name_(options_.log_name.empty() ? program_name(options_.name) : options_.log_name) {
  // SIGINT/SIGTERM are blocked in every thread (DDS threads inherit the mask) and taken by signal_loop.
  if (options_.handle_signals) {
    sigset_t set = shutdown_signals();
    if (pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0)
      throw std::runtime_error("cannot block SIGINT/SIGTERM");
    signal_thread_ = std::thread([this] { signal_loop(); });
  }
  try {
    participant_ = std::make_unique<Participant>(options_.domain_id, options_.participant_profile,
                                                 options_.participant_settings, "rehab/" + options_.name);
    diagnostics_ = std::make_unique<std::remove_reference_t<decltype(*diagnostics_)>>(*participant_,
                                                                                      topics::kDiagnostics);
    commands_ = std::make_unique<std::remove_reference_t<decltype(*commands_)>>(
        *participant_, topics::kLifecycleCommand,
        [this](rehab_msgs::msg::LifecycleCommand&& cmd) { post([this, cmd] { on_command(cmd); }); });
  } catch (...) {
    commands_.reset();
    diagnostics_.reset();
    participant_.reset();
    stop_signal_thread();
    throw;
  }
}

Node::~Node() {
  commands_.reset();
  diagnostics_.reset();
  participant_.reset();
  stop_signal_thread();
}

void Node::stop_signal_thread() {
  if (!signal_thread_.joinable()) return;
  stopping_ = true;
  pthread_kill(signal_thread_.native_handle(), SIGTERM);
  signal_thread_.join();
}

void Node::signal_loop() {
  const sigset_t set = shutdown_signals();
  for (;;) {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) continue;
    if (stopping_) return;
    if (++signals_ > 1) {
      // A second signal while shutting down: give up on a clean exit.
      std::_Exit(128 + sig);
    }
    request(Transition::kShutdown, sig == SIGINT ? "SIGINT" : "SIGTERM");
  }
}

void Node::post(std::function<void()> work) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(work));
  }
  cv_.notify_one();
}

void Node::run_or_post(std::function<void()> work) {
  std::unique_lock<std::mutex> component_lock(component_mutex_, std::try_to_lock);
  if (component_lock.owns_lock() && running_) {
    bool idle = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      idle = queue_.empty() && !inline_failure_;
    }
    if (idle) {
      try {
        work();
      } catch (...) {
        // As if it had run on the loop: the loop rethrows it (run_node reports it, exit 3).
        std::lock_guard<std::mutex> lock(mutex_);
        inline_failure_ = std::current_exception();
        cv_.notify_one();
      }
      return;
    }
  }
  if (component_lock.owns_lock()) component_lock.unlock();
  post(std::move(work));
}

void Node::request(Transition t, const std::string& reason) {
  post([this, t, reason] { transition(t, reason); });
}

void Node::on_command(const rehab_msgs::msg::LifecycleCommand& cmd) {
  if (!cmd.node().empty() && cmd.node() != options_.name) return;
  // Counted and published at once, whatever comes of it: a tool that sent it sees it arrived.
  ++commands_received_;
  struct PublishWhenDone {
    Node& node;
    ~PublishWhenDone() { node.publish_diagnostics(); }
  } publish_when_done{*this};
  const std::optional<Transition> t = transition_from_id(cmd.transition());
  if (!t) {
    bool taken = false;
    try {
      taken = component_ != nullptr && component_->on_command(cmd.transition());
    } catch (const std::exception& e) {
      std::cerr << log_name_ << ": error: command " << static_cast<int>(cmd.transition())
                << " failed: " << e.what() << "\n";
      taken = true;
    }
    if (taken) return;
    // A session command broadcast to every node is not an error for the nodes without sessions.
    if (cmd.node().empty() && cmd.transition() >= 10) return;
    ++commands_ignored_;
    std::cerr << log_name_ << ": ignoring lifecycle command with unknown transition id "
              << static_cast<int>(cmd.transition()) << "\n";
    return;
  }
  transition(*t, "command");
}

void Node::transition(Transition t, const std::string& reason) {
  Component& c = *component_;
  const LifecycleState from = lifecycle_.state();
  const TransitionOutcome out = lifecycle_.request(t, [&] {
    try {
      switch (t) {
        case Transition::kConfigure:
          c.on_configure();
          break;
        case Transition::kCleanup:
          c.on_cleanup();
          break;
        case Transition::kActivate:
          c.on_activate();
          break;
        case Transition::kDeactivate:
          c.on_deactivate();
          break;
        case Transition::kShutdown:
          if (from == LifecycleState::kActive) c.on_deactivate();
          if (from != LifecycleState::kUnconfigured) c.on_cleanup();
          c.on_shutdown();
          break;
      }
      return CallbackResult::kSuccess;
    } catch (const std::exception& e) {
      last_error_ = std::string(to_string(t)) + " failed: " + e.what();
      last_error_is_input_ = dynamic_cast<const InputError*>(&e) != nullptr;  // a user's mistake, exit 2
      return CallbackResult::kFailure;
    }
  });
  if (!out.allowed) {
    ++commands_ignored_;
    std::cerr << log_name_ << ": " << to_string(t) << " (" << reason << ") is not allowed in state "
              << to_string(from) << "; ignored\n";
    return;
  }
  if (!out.succeeded) {
    std::cerr << log_name_ << ": error: " << last_error_ << "\n";
  } else {
    std::cerr << log_name_ << ": " << to_string(from) << " -> " << to_string(out.to) << " (" << reason
              << ")\n";
  }
  if (out.to == LifecycleState::kActive && from != LifecycleState::kActive) next_tick_ = Clock::now();
  if (out.to != LifecycleState::kActive) next_tick_ = Clock::time_point::max();
  publish_diagnostics();  // a state change is visible at once, not only at the next period
}

void Node::publish_diagnostics() {
  Diagnosis d;
  if (component_ != nullptr) component_->diagnose(d);
  if (!last_error_.empty()) d.raise(2, last_error_);
  diagnostic_msgs::msg::DiagnosticArray msg;
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  msg.header().stamp().sec(
      static_cast<std::int32_t>(std::chrono::duration_cast<std::chrono::seconds>(now).count()));
  msg.header().stamp().nanosec(static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(now).count() % 1000000000LL));
  diagnostic_msgs::msg::DiagnosticStatus status;
  status.level(d.level);
  status.name("rehab/" + options_.name);
  status.hardware_id(hostname_);
  status.message(std::string(to_string(lifecycle_.state())) + (d.message.empty() ? "" : ": " + d.message));
  std::vector<diagnostic_msgs::msg::KeyValue> values;
  auto kv = [&](const std::string& k, const std::string& v) {
    diagnostic_msgs::msg::KeyValue x;
    x.key(k);
    x.value(v);
    values.push_back(std::move(x));
  };
  kv("state", std::string(to_string(lifecycle_.state())));
  kv("domain_id", std::to_string(options_.domain_id));
  kv("commands_received", std::to_string(commands_received_));
  kv("commands_ignored", std::to_string(commands_ignored_));
  kv("diagnostics_write_failures", std::to_string(diagnostics_->failures()));
  for (const auto& [k, v] : d.values) kv(k, v);
  status.values(std::move(values));
  msg.status().push_back(std::move(status));
  // A failure is counted by the writer and shown in the next status (diagnostics_write_failures).
  (void)diagnostics_->write(msg);
}

int Node::run(Component& component) {
  std::unique_lock<std::mutex> component_lock(component_mutex_);
  component_ = &component;
  if (options_.autostart) {
    // A component started to run at once that cannot configure or activate is of no use: it exits.
    transition(Transition::kConfigure, "autostart");
    if (lifecycle_.state() == LifecycleState::kInactive) transition(Transition::kActivate, "autostart");
    if (lifecycle_.state() != LifecycleState::kActive) {
      transition(Transition::kShutdown, "autostart failed");
      component_ = nullptr;
      return last_error_is_input_ ? 2 : 3;
    }
  }
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.diagnostics_period_s));
  Clock::time_point next_diag = Clock::now();
  running_ = true;
  struct NotRunningWhenDone {
    Node& node;
    std::unique_lock<std::mutex>& lock;
    ~NotRunningWhenDone() {
      if (!lock.owns_lock()) lock.lock();
      node.running_ = false;
    }
  } not_running_when_done{*this, component_lock};
  while (lifecycle_.state() != LifecycleState::kFinalized) {
    std::deque<std::function<void()>> work;
    const Clock::time_point wake =
        std::min({next_tick_, next_diag, Clock::now() + std::chrono::milliseconds(200)});
    component_lock.unlock();  // idle: a DDS sample may now run inline (run_or_post)
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_until(lock, wake, [this] { return !queue_.empty() || inline_failure_; });
    }
    // The component first, then the queue: taken the other way round, a sample arriving between the swap and
    // the lock would find the queue empty and run inline before the work just taken out of it (a newer
    // setpoint before an older one, a sample before the command queued ahead of it). Never mutex_ while
    // waiting for component_mutex_: run_or_post holds the component while it takes mutex_.
    component_lock.lock();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (inline_failure_) std::rethrow_exception(std::exchange(inline_failure_, nullptr));
      work.swap(queue_);
    }
    for (auto& w : work) {
      w();
      if (lifecycle_.state() == LifecycleState::kFinalized) break;
    }
    if (lifecycle_.state() == LifecycleState::kFinalized) break;
    Clock::time_point now = Clock::now();
    if (active() && now >= next_tick_) {
      try {
        next_tick_ = component.on_tick(now);
      } catch (const std::exception& e) {
        last_error_ = std::string("tick failed: ") + e.what();
        std::cerr << log_name_ << ": error: " << last_error_ << "; deactivating\n";
        transition(Transition::kDeactivate, "tick error");
      }
    }
    now = Clock::now();
    if (now >= next_diag) {
      publish_diagnostics();
      next_diag += period;
      if (next_diag < now) next_diag = now + period;
    }
  }
  running_ = false;  // from here samples are queued for no one, as before the loop (the guard: on a throw)
  // The final status (state finalized, the command that ended it) reaches the tools before the participant
  // goes: `rehab lifecycle set ... shutdown` waits for it.
  if (diagnostics_->matched() > 0) (void)diagnostics_->wait_for_acknowledgments(1.0);
  component_ = nullptr;
  return 0;
}

Params node_params(const NodeSpec& spec, const NodeCommandLine& cmd) {
  Params params = Params::from_yaml_file(cmd.params_file, spec.name);
  for (const auto& entry : cmd.flag_values) {
    const std::string& name = entry.first;  // not a structured binding: the lambda captures it (C++17)
    const auto flag = std::find_if(spec.flags.begin(), spec.flags.end(),
                                   [&](const ParamFlag& f) { return f.param == name; });
    params.set(name, entry.second, flag != spec.flags.end() ? flag->flag : "--param");
  }
  if (!cmd.secure_dir.empty()) params.set("dds.secure_dir", cmd.secure_dir, "--secure");
  for (std::size_t i = 0; i < cmd.overrides.size(); ++i)
    params.set_override(cmd.overrides[i],
                        i < cmd.override_sources.size() ? cmd.override_sources[i] : std::string("--param"));
  return params;
}

Node::Options node_options(const NodeSpec& spec, const NodeCommandLine& cmd, Params& params) {
  Node::Options opt;
  opt.name = spec.name;
  // As in ROS 2, ROS_DOMAIN_ID picks the domain; an explicit --domain or --param dds.domain_id wins.
  opt.domain_id = static_cast<int>(params.get_int("dds.domain_id", 0, 0, 232));
  const bool domain_param_given =
      std::any_of(cmd.overrides.begin(), cmd.overrides.end(),
                  [](const std::string& o) { return o.compare(0, 14, "dds.domain_id=") == 0; });
  if (const std::optional<int> env = ros_domain_id(); env && !domain_param_given) opt.domain_id = *env;
  if (cmd.domain >= 0) opt.domain_id = cmd.domain;
  opt.participant_profile = params.get_string("dds.participant_profile", "rehab_loopback");
  parse_network_settings(params.get_string("dds.interfaces", ""), "parameter dds.interfaces",
                         params.get_string("dds.discovery_servers", ""), "parameter dds.discovery_servers",
                         opt.participant_settings);
  opt.participant_settings.secure_dir = params.get_string("dds.secure_dir", "");
  opt.participant_settings.identity = params.get_string("dds.identity", "");
  if (opt.participant_settings.identity.empty()) opt.participant_settings.identity = spec.name;
  opt.autostart = params.get_bool("lifecycle.autostart", false);
  opt.diagnostics_period_s = params.get_double("diagnostics.period_s", 1.0, 0.05, 60.0);
  return opt;
}

std::string config_path(const std::string& file_name) {
  return std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/" + file_name;
}

int run_node(int argc, char** argv, const NodeSpec& spec, const ComponentFactory& factory) {
  const std::string prog = program_name(spec.name);
  CLI::App app(spec.summary, prog);
  const std::string config_dir = REHAB_COMPONENTS_CONFIG_DIR;
  std::string params_file = config_dir + "/" + spec.name + ".params.yaml";
  std::string qos_file = config_dir + "/qos_profiles.xml";
  std::vector<std::string> overrides;
  int domain = -1;
  app.add_option("--params", params_file, "ROS 2-style params file (entry '" + spec.name + "' or '/**')")
      ->capture_default_str();
  app.add_option("--param", overrides, "override a parameter: NAME=VALUE (repeatable)");
  app.add_option("--domain", domain,
                 "DDS domain id, 0-232 (default: ROS_DOMAIN_ID if set, else parameter dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--qos-profiles", qos_file, "Fast DDS XML profiles file")->capture_default_str();
  std::string secure_dir;
  app.add_option("--secure", secure_dir,
                 "DDS-Security with the rig's keys in DIR (rehab keys init; parameter dds.secure_dir)");
  std::vector<std::pair<const ParamFlag*, std::string>> flag_values;
  std::vector<std::string> flag_storage(spec.flags.size());
  std::vector<CLI::Option*> flag_options(spec.flags.size());
  for (std::size_t i = 0; i < spec.flags.size(); ++i) {
    const ParamFlag& f = spec.flags[i];
    flag_options[i] = f.is_switch
                          ? app.add_flag(f.flag)->description(f.help + " (parameter " + f.param + "=true)")
                          : app.add_option(f.flag, flag_storage[i], f.help + " (parameter " + f.param + ")");
  }
  rehab::cli::add_version_flags(app, kSoftwareVersion);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rehab::cli::exit_on_parse_error(app, e, std::vector<std::string>(argv + 1, argv + argc));
  }
  return exit_code_of(prog, [&] {
    NodeCommandLine cmd;
    cmd.params_file = params_file;
    for (std::size_t i = 0; i < spec.flags.size(); ++i)
      if (flag_options[i]->count() > 0)
        cmd.flag_values.emplace_back(spec.flags[i].param, spec.flags[i].is_switch ? "true" : flag_storage[i]);
    cmd.overrides = overrides;
    cmd.domain = domain;
    cmd.secure_dir = secure_dir;
    Params params = node_params(spec, cmd);
    const Node::Options opt = node_options(spec, cmd, params);

    load_profiles(qos_file);
    Node node(opt);
    std::unique_ptr<Component> component = factory(node, params);
    params.check_all_declared();
    std::cerr << prog << ": domain " << opt.domain_id << ", profile " << opt.participant_profile
              << describe(opt.participant_settings) << ", params " << params_file
              << (opt.autostart ? ", autostart" : ", waiting for lifecycle commands") << "\n";
    const int rc = node.run(*component);
    component.reset();
    return rc;
  });
}

}  // namespace rehab::components
