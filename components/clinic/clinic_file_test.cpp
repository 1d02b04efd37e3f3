// parse_clinic_text: every patient on its own domain with its own mapper command line; every mistake an
// InputError naming the file, the field and what is wrong.
#include "clinic_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

ClinicFile parse(const std::string& text) { return parse_clinic_text(text, "c.yaml", "/cfg"); }

// The message of the InputError that parsing `text` throws (a test failure when it throws none).
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return "";
}

TEST(ClinicFile, EachPatientGetsItsDomainParamsFileSharedThenOwnParametersAndKeys) {
  const ClinicFile c = parse(
      "parameters:\n"
      "  dds: {participant_profile: rehab_lan, interfaces: 10.0.0.2}\n"
      "patients:\n"
      "  - id: bed-1\n"
      "    domain: 11\n"
      "    parameters: {model: {file: out/bed-1/model.yaml}}\n"
      "  - id: Bed_2.b\n"
      "    domain: 0\n"
      "    params: clinic/bed-2.params.yaml\n"
      "    secure: keys/bed-2\n"
      "    parameters:\n"
      "      model: {file: out/bed-2/model.yaml}\n"
      "      dds: {interfaces: 10.0.1.2}\n");
  ASSERT_EQ(c.patients.size(), 2u);
  const ClinicPatient& a = c.patients[0];
  EXPECT_EQ(a.id, "bed-1");
  EXPECT_EQ(a.mapper.domain, 11);
  EXPECT_EQ(a.mapper.params_file, "/cfg/mapper.params.yaml");
  EXPECT_EQ(a.mapper.secure_dir, "");
  EXPECT_EQ(a.mapper.overrides,
            (std::vector<std::string>{"dds.participant_profile=rehab_lan", "dds.interfaces=10.0.0.2",
                                      "model.file=out/bed-1/model.yaml"}));
  const ClinicPatient& b = c.patients[1];
  EXPECT_EQ(b.id, "Bed_2.b");
  EXPECT_EQ(b.mapper.domain, 0);
  EXPECT_EQ(b.mapper.params_file, "clinic/bed-2.params.yaml");
  EXPECT_EQ(b.mapper.secure_dir, "keys/bed-2");
  // The patient's own parameters come after the shared ones: a later setting of a name wins (Params).
  EXPECT_EQ(b.mapper.overrides,
            (std::vector<std::string>{"dds.participant_profile=rehab_lan", "dds.interfaces=10.0.0.2",
                                      "model.file=out/bed-2/model.yaml", "dds.interfaces=10.0.1.2"}));
  for (const ClinicPatient& p : c.patients) EXPECT_TRUE(p.mapper.flag_values.empty());
  // A mistake in a parameter's value names the clinic file and where in it (Params' messages): the shared
  // parameters or the patient's own.
  EXPECT_EQ(a.mapper.override_sources, (std::vector<std::string>{"c.yaml (parameters)", "c.yaml (parameters)",
                                                                 "c.yaml (patient bed-1)"}));
  EXPECT_EQ(b.mapper.override_sources.size(), b.mapper.overrides.size());
  EXPECT_EQ(b.mapper.override_sources.back(), "c.yaml (patient Bed_2.b)");
}

TEST(ClinicFile, TheWholeDomainRangeIsTakenAndNothingBeyond) {
  EXPECT_EQ(parse("patients: [{id: a, domain: 232}]").patients[0].mapper.domain, 232);
  EXPECT_EQ(error_of("patients: [{id: a, domain: 233}]"),
            "c.yaml: patients[0].domain: '233' is not a whole number 0-232");
  EXPECT_EQ(error_of("patients: [{id: a, domain: -1}]"),
            "c.yaml: patients[0].domain: '-1' is not a whole number 0-232");
  EXPECT_EQ(error_of("patients: [{id: a, domain: 7.5}]"),
            "c.yaml: patients[0].domain: '7.5' is not a whole number 0-232");
  EXPECT_EQ(error_of("patients: [{id: a, domain: seven}]"),
            "c.yaml: patients[0].domain: 'seven' is not a whole number 0-232");
}

TEST(ClinicFile, TwoPatientsOnOneDomainOrOneIdTwiceAreRefusedNamingTheFirst) {
  EXPECT_EQ(
      error_of("patients:\n  - {id: a, domain: 11}\n  - {id: b, domain: 12}\n  - {id: c, domain: 11}\n"),
      "c.yaml: patients[2].domain: 11 is patient 'a''s domain too: one patient per domain (two mappers "
      "on one domain would take each other's arm samples and lifecycle commands)");
  EXPECT_EQ(error_of("patients:\n  - {id: a, domain: 11}\n  - {id: a, domain: 12}\n"),
            "c.yaml: patients[1].id: 'a' is patients[0]'s id too: each patient once");
}

TEST(ClinicFile, MissingOrMalformedFieldsAreNamed) {
  EXPECT_EQ(error_of("patients: [{domain: 11}]"),
            "c.yaml: patients[0].id: missing (a single value is needed)");
  EXPECT_EQ(error_of("patients: [{id: a}]"),
            "c.yaml: patients[0].domain: missing (a single value is needed)");
  EXPECT_EQ(error_of("patients: [{id: a, domain: }]"),
            "c.yaml: patients[0].domain: empty (a single value is needed)");
  EXPECT_EQ(error_of("patients: [{id: 'bed 1', domain: 1}]"),
            "c.yaml: patients[0].id: 'bed 1' must be 1-64 letters, digits, '.', '_' or '-'");
  EXPECT_EQ(
      error_of("patients: [{id: " + std::string(65, 'x') + ", domain: 1}]"),
      "c.yaml: patients[0].id: '" + std::string(65, 'x') + "' must be 1-64 letters, digits, '.', '_' or '-'");
  EXPECT_EQ(error_of("patients: [{id: [a], domain: 1}]"), "c.yaml: patients[0].id: must be a single value");
  EXPECT_EQ(error_of("patients: [{id: a, domain: 1, model: m.yaml}]"),
            "c.yaml: patients[0]: unknown field 'model' (known: domain, id, parameters, params, secure)");
  EXPECT_EQ(error_of("patients: [{id: a, domain: 1, params: ''}]"),
            "c.yaml: patients[0].params: the file name is empty");
  EXPECT_EQ(error_of("patients: [{id: a, domain: 1, secure: ''}]"),
            "c.yaml: patients[0].secure: the folder name is empty");
  EXPECT_EQ(error_of("patients: [{id: a, domain: 1, parameters: [model.file=m.yaml]}]"),
            "c.yaml: patients[0].parameters: must be a map of name: value");
  EXPECT_EQ(error_of("patients: [{id: a, domain: 1, parameters: {model: {file: [a, b]}}}]"),
            "c.yaml: patients[0].parameters.model.file: a parameter value must be a single value");
  EXPECT_EQ(error_of("patients: [a]"),
            "c.yaml: patients[0]: must be a map (id, domain, params, parameters, secure)");
}

TEST(ClinicFile, TheDomainIsThePatientsFieldNeverAParameter) {
  EXPECT_EQ(error_of("patients: [{id: a, domain: 1, parameters: {dds: {domain_id: 2}}}]"),
            "c.yaml: patients[0].parameters: dds.domain_id: a patient's domain is its `domain` field, not a "
            "parameter");
  EXPECT_EQ(error_of("parameters: {dds: {domain_id: 2}}\npatients: [{id: a, domain: 1}]"),
            "c.yaml: parameters: dds.domain_id: a patient's domain is its `domain` field, not a parameter");
}

TEST(ClinicFile, AFileWithoutPatientsOrNotAClinicFileIsRefused) {
  EXPECT_EQ(error_of("patients: []"), "c.yaml: patients: must be a non-empty list of {id, domain, ...}");
  EXPECT_EQ(error_of("parameters: {}"), "c.yaml: patients: must be a non-empty list of {id, domain, ...}");
  EXPECT_EQ(error_of("patients: {id: a, domain: 1}"),
            "c.yaml: patients: must be a non-empty list of {id, domain, ...}");
  EXPECT_EQ(error_of("- a\n- b\n"), "c.yaml: must be a map with a `patients` list");
  EXPECT_EQ(error_of(""), "c.yaml: must be a map with a `patients` list");
  EXPECT_EQ(error_of("nodes: []\npatients: [{id: a, domain: 1}]"),
            "c.yaml: unknown field 'nodes' (known: parameters, patients)");
  EXPECT_EQ(error_of("patients: [{id: a, domain: 1}").rfind("c.yaml: not valid YAML: ", 0), 0u);
}

TEST(ClinicFile, AFileThatCannotBeReadIsNamed) {
  EXPECT_THROW(
      {
        try {
          parse_clinic_file("/nonexistent/clinic.yaml", "/cfg");
        } catch (const InputError& e) {
          EXPECT_STREQ(e.what(), "/nonexistent/clinic.yaml: cannot read the clinic file");
          throw;
        }
      },
      InputError);
  const std::filesystem::path f =
      std::filesystem::temp_directory_path() / ("clinic_file_test_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(f) << "patients: [{id: a, domain: 3}]\n";
  EXPECT_EQ(parse_clinic_file(f.string(), "/cfg").patients.at(0).mapper.domain, 3);
  std::filesystem::remove(f);
}

}  // namespace
}  // namespace rehab::components
