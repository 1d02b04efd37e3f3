// What the DDS subcommands of `rehab` (topic, lifecycle) share: the participant options, Ctrl-C handling,
// deadlines and the mapping of DDS failures to exit code 3.
//
//   DdsOptions dds;
//   dds.add_to(*cmd);  // --domain, --qos-profiles, --participant-profile, --interfaces, --discovery-servers,
//                      // --secure, --identity
//   cmd->callback([&] { with_dds_errors("rehab topic", [&] { ... }); });
#pragma once

#include <signal.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <functional>
#include <string>

#include "rehab/components/dds.hpp"

namespace rehab::cli {

using SteadyClock = std::chrono::steady_clock;

// The participant a tool joins with: the components' profiles file and, by default, the loopback profile.
struct DdsOptions {
  int domain = 0;            // --domain, else ROS_DOMAIN_ID, else 0
  std::string domain_error;  // a malformed ROS_DOMAIN_ID, raised by settings() unless --domain was given
  std::string qos_profiles;  // default: the components' components/config/qos_profiles.xml
  std::string participant_profile = "rehab_loopback";
  std::string interfaces;             // --interfaces: as the components' dds.interfaces
  std::string discovery_servers;      // --discovery-servers: as dds.discovery_servers
  std::string secure_dir;             // --secure DIR: DDS-Security with the rig's keys (rehab keys init)
  std::string identity = "operator";  // --identity NAME of DIR (the tools' default; record: recorder)
  DdsOptions();
  void add_to(CLI::App& cmd);
  // The multi-host settings of --interfaces and --discovery-servers (an InputError when malformed) and the
  // security of --secure and --identity.
  rehab::components::ParticipantSettings settings() const;

 private:
  CLI::Option* domain_option_ = nullptr;
};

// SIGINT / SIGTERM set a flag for as long as this object lives (the previous handlers come back after).
class StopOnSignal final {
 public:
  StopOnSignal();
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
  bool stopped() const;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

SteadyClock::time_point deadline(double seconds);
void sleep_a_bit();  // the polling step of the tools' wait loops (20 ms)

// Runs `body`; a rehab::components::DdsError becomes "<tool>: DDS error: ..." and exit code 3, as in the
// components (CLI11 would otherwise report it as an internal error).
void with_dds_errors(const std::string& tool, const std::function<void()>& body);

}  // namespace rehab::cli
