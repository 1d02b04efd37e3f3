// The checked reads of a YAML file's fields shared by the rig's own file formats (the launch file,
// tools/rehab/launch_file.cpp; the clinic file, components/clinic/clinic_file.cpp). Each mistake is an
// InputError naming where it is: `where` is the field's path as the user reads it ("rig.launch.yaml:
// nodes[2].parameters.model"), so the message says which file and which field and what is wrong.
//
//   const YAML::Node patient = root["patients"][0];
//   check_fields(patient, {"id", "domain", "params", "parameters"}, "clinic.yaml: patients[0]");
//   const int domain = yaml_integer(patient["domain"], "clinic.yaml: patients[0].domain", 0, 232);
//   std::vector<std::string> assignments;   // "model.file=out/model.yaml", as --param takes them
//   flatten_parameters(patient["parameters"], "", "clinic.yaml: patients[0].parameters", assignments);
#pragma once

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>
#include <vector>

namespace rehab::components {

// The single value of `n` as text; a map, a list, an empty or a missing field is an InputError.
std::string yaml_scalar(const YAML::Node& n, const std::string& where);

// `n` a whole number min..max; anything else (text, a fraction, out of range) is an InputError.
int yaml_integer(const YAML::Node& n, const std::string& where, long min, long max);

// An InputError for the first field of the map `map` not in `known` (the known ones listed): a misspelt
// field is refused, not ignored.
void check_fields(const YAML::Node& map, const std::set<std::string>& known, const std::string& where);

// A nested map of parameters as the NAME=VALUE assignments of --param (nested maps flatten to dotted
// names: {model: {file: m.yaml}} -> "model.file=m.yaml"), appended to `out` in the file's order; a list
// value is an InputError.
void flatten_parameters(const YAML::Node& n, const std::string& prefix, const std::string& where,
                        std::vector<std::string>& out);

}  // namespace rehab::components
