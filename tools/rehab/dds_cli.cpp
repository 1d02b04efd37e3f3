#include "dds_cli.hpp"

#include <algorithm>
#include <atomic>
#include <iostream>
#include <thread>

#include "rehab/core/error.hpp"

namespace rehab::cli {
namespace {
std::atomic<int> g_stop_signals{0};
void on_stop_signal(int) { g_stop_signals.fetch_add(1); }
}  // namespace

// The default domain is read when the command line is built: a malformed ROS_DOMAIN_ID is reported by the
// command that needs it (DdsOptions::settings), not by `rehab --help`.
DdsOptions::DdsOptions() : qos_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml") {
  try {
    domain = rehab::components::ros_domain_id().value_or(0);
  } catch (const InputError& e) {
    domain_error = e.what();
  }
}

void DdsOptions::add_to(CLI::App& cmd) {
  domain_option_ = cmd.add_option("--domain", domain, "DDS domain id (default: ROS_DOMAIN_ID, else 0)")
                       ->check(CLI::Range(0, 232));
  cmd.add_option("--qos-profiles", qos_profiles, "Fast DDS XML profiles file (as the components)");
  cmd.add_option(
      "--participant-profile", participant_profile,
      "participant profile: rehab_loopback (this computer), rehab_local (this computer, shared memory), "
      "rehab_lan (hosts, multicast discovery) "
      "or rehab_lan_ds (hosts, discovery servers)");
  cmd.add_option("--interfaces", interfaces,
                 "this host's rig-network IPv4 addresses DDS may use, comma-separated (as dds.interfaces)");
  cmd.add_option(
      "--discovery-servers", discovery_servers,
      "discovery servers IPv4:port;IPv4:port, by server id (as dds.discovery_servers; rehab_lan_ds)");
  cmd.add_option("--secure", secure_dir, "DDS-Security with the rig's keys in DIR (rehab keys init)");
  cmd.add_option("--identity", identity, "with --secure: the identity of DIR to run as")
      ->capture_default_str();
}

rehab::components::ParticipantSettings DdsOptions::settings() const {
  if (!domain_error.empty() && (domain_option_ == nullptr || domain_option_->count() == 0))
    throw InputError(domain_error);
  rehab::components::ParticipantSettings s;
  rehab::components::parse_network_settings(interfaces, "--interfaces", discovery_servers,
                                            "--discovery-servers", s);
  s.secure_dir = secure_dir;
  s.identity = identity;
  return s;
}

StopOnSignal::StopOnSignal() {
  g_stop_signals.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopOnSignal::~StopOnSignal() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

bool StopOnSignal::stopped() const { return g_stop_signals.load() > 0; }

SteadyClock::time_point deadline(double seconds) {
  return SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(
                                  std::chrono::duration<double>(std::max(0.0, seconds)));
}

void sleep_a_bit() { std::this_thread::sleep_for(std::chrono::milliseconds(20)); }

void with_dds_errors(const std::string& tool, const std::function<void()>& body) {
  try {
    body();
  } catch (const rehab::components::DdsError& e) {
    std::cerr << tool << ": DDS error: " << e.what() << "\n";
    throw CLI::RuntimeError(3);
  }
}

}  // namespace rehab::cli
