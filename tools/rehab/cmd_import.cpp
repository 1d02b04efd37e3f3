#include <cmath>
#include <filesystem>
#include <iostream>
#include <set>

#include "commands.hpp"
#include "rehab/core/error.hpp"
#include "rehab/version.hpp"

namespace rehab::cli {

void add_import_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("import", "Convert recordings (.c3d .bvh .amc .csv) to canonical CSV trials");
  auto inputs = std::make_shared<std::vector<std::string>>();
  auto out_dir = std::make_shared<std::string>();
  auto opts = std::make_shared<InputOptions>();
  cmd->add_option("inputs", *inputs, "Files or folders to import")->required();
  cmd->add_option("-o,--output", *out_dir, "Folder for the .csv files")->required();
  opts->add_to(*cmd);
  cmd->callback([=] {
    check_output_folder(*out_dir, "-o");
    const io::LoadOptions load = opts->load_options();
    // Read every input before writing anything: a bad file leaves no half-done import behind.
    std::vector<std::pair<std::string, Trial>> trials;
    for (const std::string& path : expand_inputs(*inputs))
      trials.emplace_back(path, io::load_trial(path, load));
    std::set<std::string> stems;
    for (const auto& [path, trial] : trials) {
      require(stems.insert(std::filesystem::path(path).stem().string()).second,
              path + ": another input has the same file name; its CSV would overwrite this one's");
    }
    std::error_code ec;
    std::filesystem::create_directories(*out_dir, ec);
    require(!ec, *out_dir + ": cannot create the output folder: " + ec.message());
    for (const auto& [path, trial] : trials) {
      const std::string out =
          (std::filesystem::path(*out_dir) / std::filesystem::path(path).stem()).string() + ".csv";
      require(!std::filesystem::exists(out) || !std::filesystem::equivalent(out, path),
              out + ": would overwrite its own input");
      io::write_canonical_csv(trial, out,
                              {{"source", std::filesystem::path(path).filename().string()},
                               {"source_sha256", io::sha256_file(path)},
                               {"source_format", trial.source_format},
                               {"converted_by", std::string("rehab import ") + kSoftwareVersion}});
      int gaps = 0;
      for (const auto& ch : trial.angles_deg)
        for (double v : ch) gaps += std::isnan(v) ? 1 : 0;
      std::cout << path << " -> " << out << ": " << trial.size() << " samples at " << trial.rate_hz << " Hz, "
                << trial.foot_strikes_s.size() << " foot strikes"
                << (gaps ? ", " + std::to_string(gaps) + " missing values" : "") << "\n";
    }
  });
}

}  // namespace rehab::cli
