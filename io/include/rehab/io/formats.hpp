// The per-format readers behind load_trial. Each returns the trial at the file's own rate, with the
// side's four angles, events converted to trial-relative seconds, and gaps as NaN.
#pragma once

#include <string>

#include "rehab/io/load.hpp"

namespace rehab::io {

Trial read_c3d(const std::string& path, const LoadOptions& options);
Trial read_bvh(const std::string& path, const LoadOptions& options);
Trial read_amc(const std::string& path, const LoadOptions& options);
Trial read_canonical_csv(const std::string& path, const LoadOptions& options);

}  // namespace rehab::io
