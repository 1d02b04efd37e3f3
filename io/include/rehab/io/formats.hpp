// The per-format readers behind load_trial. Each returns the trial at the file's own rate, with the
// side's four angles, events converted to trial-relative seconds, and gaps as NaN.
//
//   rehab::Trial t = rehab::io::parse_bvh(text, "walk.bvh", options);  // bytes in memory (fuzz targets)
//   t = rehab::io::conform_trial(std::move(t), options);                // what load_trial adds: checks, rate
//
// The parse_* functions are the readers themselves: the read_* ones only read the file's bytes first.
// `source_name` starts every error message, as the path does for the read_* ones.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rehab/io/load.hpp"

namespace rehab::io {

Trial read_c3d(const std::string& path, const LoadOptions& options);
Trial read_bvh(const std::string& path, const LoadOptions& options);
Trial read_amc(const std::string& path, const LoadOptions& options);
Trial read_canonical_csv(const std::string& path, const LoadOptions& options);

Trial parse_c3d(std::string_view bytes, const std::string& source_name, const LoadOptions& options);
Trial parse_bvh(std::string_view text, const std::string& source_name, const LoadOptions& options);
// AMC motion with its ASF skeleton; errors name amc_name or asf_name, whichever file is at fault.
Trial parse_amc(std::string_view amc_text, const std::string& amc_name, std::string_view asf_text,
                const std::string& asf_name, const LoadOptions& options);
Trial parse_canonical_csv(std::string_view text, const std::string& source_name, const LoadOptions& options);

// The canonical CSV text write_canonical_csv writes (`path` names the file in errors).
std::string canonical_csv_text(const Trial& trial, const std::string& path,
                               const std::vector<std::pair<std::string, std::string>>& provenance);

// What load_trial does after a reader: validate the trial, resample it to options.rate_hz (0: keep).
Trial conform_trial(Trial trial, const LoadOptions& options);

}  // namespace rehab::io
