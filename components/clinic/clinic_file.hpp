// The clinic file of rehab-clinic (docs/COMPONENTS.md "A clinic server"): the patients one server maps,
// each on the DDS domain of the patient's own rig. Pure: parses and checks, reads no other file, starts
// nothing; unit-tested (clinic_file_test.cpp).
//
//   # clinic.yaml
//   parameters:                       # optional: every patient's mapper, before the patient's own
//     dds: {participant_profile: rehab_lan, interfaces: 10.0.0.2}
//   patients:
//     - id: bed-1                     # names the patient in the server's log: letters, digits, . _ -
//       domain: 11                    # the patient's rig's domain, 0-232; one patient per domain
//       parameters: {model: {file: out/bed-1/model.yaml}}
//     - id: bed-2
//       domain: 12
//       params: clinic/bed-2.mapper.params.yaml   # optional: the mapper's params file (default: the
//                                                 # component's own, components/config/mapper.params.yaml)
//       secure: keys/bed-2            # optional: the patient's rig keys (`rehab keys init`), as 'mapper'
//       parameters: {model: {file: out/bed-2/model.yaml}}
//
//   const ClinicFile clinic = parse_clinic_file("clinic.yaml", "components/config");
//   // clinic.patients[1].mapper.domain == 12, .secure_dir == "keys/bed-2",
//   // .overrides == {"dds.participant_profile=rehab_lan", "dds.interfaces=10.0.0.2",
//   //                "model.file=out/bed-2/model.yaml"}
//
// Every mistake is an InputError naming the file, the field and what is wrong: a missing or malformed file,
// an unknown field, no patients, an id missing, malformed or given twice, a domain missing, out of range or
// given twice (two mappers on one domain would take each other's arm samples and lifecycle commands), a
// domain set through `parameters` (dds.domain_id: the patient's `domain` says it). Relative paths are taken
// from the current folder, as the components and the launch file take them.
#pragma once

#include <string>
#include <vector>

#include "rehab/components/node.hpp"

namespace rehab::components {

struct ClinicPatient {
  std::string id;
  NodeCommandLine mapper;  // the patient's mapper node as its own process's command line would give it
};

struct ClinicFile {
  std::vector<ClinicPatient> patients;  // in the file's order
};

// `config_dir`: where the mapper's own params file is (mapper.params.yaml), the default `params`.
ClinicFile parse_clinic_text(const std::string& text, const std::string& path, const std::string& config_dir);
ClinicFile parse_clinic_file(const std::string& path, const std::string& config_dir);

}  // namespace rehab::components
