// rehab-clinic: a clinic server mapping many patients in one process (docs/COMPONENTS.md "A clinic
// server").
//
//   rehab-clinic --patients clinic.yaml          # the clinic file: clinic_file.hpp
//
// Each patient of the clinic file gets a mapper node of its own on the patient's DDS domain: the same
// component rehab-mapper runs (mapper_component.hpp), named `mapper`, with its own participant (as the
// patient's identity where the patient's rig is secure), lifecycle, parameters, diagnostics and loop
// thread. From the patient's rig (its sensor bridge, actuator bridge, console, `rehab lifecycle`, bags) the
// clinic's mapper is that rig's mapper; no patient's rig sees another's. What the patients share is the
// process: its memory, its CPU and its failure. The whole clinic file is checked, and every patient's node
// built, before any runs: a mistake anywhere exits 2 naming the patient and the field, and nothing runs. At
// run time one patient's failure (a model refused at configure, a fault) ends that patient's mapper alone
// and the others run on; the server exits when every patient's mapper has ended, with the first failing
// one's code. A crash of the process ends every patient's mapper: each rig's actuator bridge then stops on
// its setpoint deadline, as for a mapper process that dies (docs/SAFETY.md).
//
// Exit codes: 0 every mapper shut down cleanly; 2 bad input (the clinic file, a params file, a model); 3 a
// DDS or internal error; CLI11's own codes (>= 100) for command-line syntax.
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>
#include <vector>

#include "clinic_file.hpp"
#include "mapper_component.hpp"
#include "node_set.hpp"
#include "rehab/cli/usage.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/core/error.hpp"
#include "rehab/version.hpp"

int main(int argc, char** argv) {
  using namespace rehab::components;
  CLI::App app(
      "rehab-clinic: a clinic server: one mapper per patient of the clinic file, each on its patient's DDS "
      "domain, in one process",
      "rehab-clinic");
  std::string clinic_file;
  std::string qos_file = std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml";
  app.add_option("--patients", clinic_file, "the clinic file: the patients, their domains and parameters")
      ->required();
  app.add_option("--qos-profiles", qos_file, "Fast DDS XML profiles file")->capture_default_str();
  rehab::cli::add_version_flags(app, rehab::kSoftwareVersion);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rehab::cli::exit_on_parse_error(app, e, std::vector<std::string>(argv + 1, argv + argc));
  }
  return exit_code_of("rehab-clinic", [&] {
    const ClinicFile clinic = parse_clinic_file(clinic_file, REHAB_COMPONENTS_CONFIG_DIR);
    std::vector<NodeToStart> nodes;
    for (const ClinicPatient& p : clinic.patients)
      nodes.push_back({"patient " + p.id, mapper_component(), p.mapper, "rehab-clinic: patient " + p.id});
    std::cerr << "rehab-clinic: " << nodes.size() << " patient" << (nodes.size() == 1 ? "" : "s") << " from "
              << clinic_file << "\n";
    return run_node_set("rehab-clinic", nodes, OnNodeFailure::kOthersRunOn, qos_file);
  });
}
