// Loading walking trials from the formats a gait lab exports, and writing the canonical CSV.
//
//   rehab::io::LoadOptions opt;              // right arm drives left leg, resampled to 100 Hz
//   opt.side = rehab::Side::kLeftArmRightLeg;
//   rehab::Trial t = rehab::io::load_trial("walk.c3d", opt);   // .c3d .bvh .amc .csv, by extension
//
// Every failure is an InputError whose message starts with the file's path and names the field or the
// byte offset and what is wrong: a file is either loaded whole or not at all.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "rehab/core/trial.hpp"

namespace rehab::io {

struct LoadOptions {
  Side side = Side::kRightArmLeftLeg;
  double rate_hz = 100.0;      // resample to this rate; 0 keeps the file's own rate
  double amc_rate_hz = 120.0;  // AMC files do not record their rate; CMU captures at 120 Hz
  std::string asf_path;        // skeleton for an .amc file; empty: found next to it (see asf_amc.cpp)
  // Role -> joint/bone name overrides for BVH and ASF skeletons. Roles: pelvis, thorax, left_hip,
  // right_hip, shoulder, elbow, wrist (driving arm), hip, knee, ankle (driven leg).
  std::map<std::string, std::string> joint_map;
  // Bags (read by the CLI with components/bag, not here): take the intact messages of a damaged MCAP file,
  // with a warning, instead of refusing it (--recover).
  bool recover_bags = false;
  // Bags without a unit marker: their angles' unit, "rad" or "deg"; empty: degrees (--angle-unit).
  std::string unmarked_bag_angle_unit;
};

// The formats load_trial understands, by lower-case file extension.
const std::vector<std::string>& supported_extensions();

Trial load_trial(const std::string& path, const LoadOptions& options);

// Canonical CSV (docs/FORMATS.md): '#'-prefixed "key: value" metadata lines, then the header
// time_s,shoulder_flexion_deg,elbow_flexion_deg,hip_flexion_deg,knee_flexion_deg and one row per sample.
// A missing sample is an empty cell. `provenance` lines are written as metadata, in order.
void write_canonical_csv(const Trial& trial, const std::string& path,
                         const std::vector<std::pair<std::string, std::string>>& provenance);

// Hex SHA-256 of a file's bytes: provenance of every input in models and reports.
std::string sha256_file(const std::string& path);

// Hex SHA-256 (FIPS 180-4, OpenSSL EVP) of bytes in memory, lower-case, 64 characters.
std::string sha256_hex(std::string_view bytes);

}  // namespace rehab::io
