#include "clinic_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

#include "rehab/components/yaml_fields.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

bool valid_id(const std::string& id) {
  return !id.empty() && id.size() <= 64 && std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

// The assignments of a `parameters` map; the domain is not one of them (the patient's `domain` is).
std::vector<std::string> parameters_of(const YAML::Node& n, const std::string& where) {
  if (!n.IsMap()) throw InputError(where + ": must be a map of name: value");
  std::vector<std::string> out;
  flatten_parameters(n, "", where, out);
  for (const std::string& a : out)
    if (a.rfind("dds.domain_id=", 0) == 0)
      throw InputError(where + ": dds.domain_id: a patient's domain is its `domain` field, not a parameter");
  return out;
}

}  // namespace

ClinicFile parse_clinic_text(const std::string& text, const std::string& path,
                             const std::string& config_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError(path + ": must be a map with a `patients` list");
  check_fields(root, {"patients", "parameters"}, path);
  std::vector<std::string> shared;
  if (root["parameters"]) shared = parameters_of(root["parameters"], path + ": parameters");
  const YAML::Node list = root["patients"];
  if (!list || !list.IsSequence() || list.size() == 0)
    throw InputError(path + ": patients: must be a non-empty list of {id, domain, ...}");

  ClinicFile out;
  std::map<std::string, std::size_t> ids;
  std::map<int, std::string> domains;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::string where = path + ": patients[" + std::to_string(k) + "]";
    const YAML::Node p = list[k];
    if (!p.IsMap()) throw InputError(where + ": must be a map (id, domain, params, parameters, secure)");
    check_fields(p, {"id", "domain", "params", "parameters", "secure"}, where);
    ClinicPatient patient;
    patient.id = yaml_scalar(p["id"], where + ".id");
    if (!valid_id(patient.id))
      throw InputError(where + ".id: '" + patient.id + "' must be 1-64 letters, digits, '.', '_' or '-'");
    if (const auto seen = ids.find(patient.id); seen != ids.end())
      throw InputError(where + ".id: '" + patient.id + "' is patients[" + std::to_string(seen->second) +
                       "]'s id too: each patient once");
    ids[patient.id] = k;
    patient.mapper.domain = yaml_integer(p["domain"], where + ".domain", 0, 232);
    if (const auto seen = domains.find(patient.mapper.domain); seen != domains.end())
      throw InputError(where + ".domain: " + std::to_string(patient.mapper.domain) + " is patient '" +
                       seen->second +
                       "''s domain too: one patient per domain (two mappers on one domain would take each "
                       "other's arm samples and lifecycle commands)");
    domains[patient.mapper.domain] = patient.id;
    patient.mapper.params_file =
        p["params"] ? yaml_scalar(p["params"], where + ".params") : config_dir + "/mapper.params.yaml";
    if (patient.mapper.params_file.empty()) throw InputError(where + ".params: the file name is empty");
    if (p["secure"]) {
      patient.mapper.secure_dir = yaml_scalar(p["secure"], where + ".secure");
      if (patient.mapper.secure_dir.empty()) throw InputError(where + ".secure: the folder name is empty");
    }
    patient.mapper.overrides = shared;
    patient.mapper.override_sources.assign(shared.size(), path + " (parameters)");
    if (p["parameters"]) {
      const std::vector<std::string> own = parameters_of(p["parameters"], where + ".parameters");
      patient.mapper.overrides.insert(patient.mapper.overrides.end(), own.begin(), own.end());
      patient.mapper.override_sources.resize(patient.mapper.overrides.size(),
                                             path + " (patient " + patient.id + ")");
    }
    out.patients.push_back(std::move(patient));
  }
  return out;
}

ClinicFile parse_clinic_file(const std::string& path, const std::string& config_dir) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the clinic file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_clinic_text(text.str(), path, config_dir);
}

}  // namespace rehab::components
