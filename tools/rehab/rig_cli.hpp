// What the DDS commands of `rehab` share (topic, record, play): the domain and profile options, stopping on
// SIGINT/SIGTERM, and DDS errors as exit 3.
//
//   DdsOptions dds;  dds.add_to(*cmd);
//   StopOnSignal stop;  while (!stop.stopped()) ...
//   with_dds_errors("rehab record", [&] { ... });
#pragma once

#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <functional>
#include <iostream>
#include <string>

#include "rehab/components/dds.hpp"

namespace rehab::cli {

struct DdsOptions {
  int domain = 0;
  std::string qos_profiles = std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml";
  std::string participant_profile = "rehab_loopback";
  void add_to(CLI::App& cmd) {
    cmd.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
    cmd.add_option("--qos-profiles", qos_profiles, "Fast DDS XML profiles file (as the components)");
    cmd.add_option("--participant-profile", participant_profile,
                   "participant profile: rehab_loopback (this computer) or rehab_lan");
  }
};

inline std::atomic<int> g_stop_signals{0};
inline void on_stop_signal(int) { g_stop_signals.fetch_add(1); }

// Counts SIGINT/SIGTERM while it lives (the previous handlers come back after), so a command can finish
// cleanly: flush, write what it has, exit 0.
class StopOnSignal final {
 public:
  StopOnSignal() {
    g_stop_signals.store(0);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopOnSignal() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
  bool stopped() const { return g_stop_signals.load() > 0; }

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// DDS failures are exit 3, as in the components (main() would call them internal errors).
inline void with_dds_errors(const std::string& command, const std::function<void()>& body) {
  try {
    body();
  } catch (const rehab::components::DdsError& e) {
    std::cerr << command << ": DDS error: " << e.what() << "\n";
    throw CLI::RuntimeError(3);
  }
}

}  // namespace rehab::cli
