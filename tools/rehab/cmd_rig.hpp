// `rehab topic`, `rehab lifecycle` (cmd_topic.cpp, cmd_lifecycle.cpp), `rehab record|play|bag` (cmd_bag.cpp),
// all DDS builds only, and `rehab launch` (cmd_launch.cpp); registered together by add_rig_commands
// (commands.hpp).
#pragma once

#include <CLI/CLI.hpp>

namespace rehab::cli {

void add_topic_command(CLI::App& app);
void add_lifecycle_command(CLI::App& app);
void add_launch_command(CLI::App& app);
void add_discovery_server_command(CLI::App& app);  // cmd_discovery_server.cpp
void add_bag_commands(CLI::App& app);
void add_safety_commands(CLI::App& app);  // estop, rearm (cmd_safety.cpp)
void add_keys_command(CLI::App& app);     // keys init|issue|check (cmd_keys.cpp)

}  // namespace rehab::cli
