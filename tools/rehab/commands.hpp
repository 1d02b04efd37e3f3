// The `rehab` subcommands; each registers itself on the app and does its work in a callback.
#pragma once

#include <CLI/CLI.hpp>
#include <vector>

#include "cli_common.hpp"
#include "rehab/calibration/calibrate.hpp"

namespace rehab::cli {

void add_import_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);

// --set name=value overrides on the method's default parameters.
MethodParams params_from_overrides(const std::vector<std::string>& overrides);

// Calibration over loaded trials, with provenance filled in (paths, hashes, cycles, date, command).
calibration::Result calibrate_trials(const std::vector<const LoadedTrial*>& trials,
                                     const MethodParams& params);

}  // namespace rehab::cli
