// The per-format readers behind load_trial. Each returns the trial at the file's own rate, with the
// side's four angles, events converted to trial-relative seconds, and gaps as NaN.
//
//   rehab::Trial t = rehab::io::parse_bvh(text, "walk.bvh", options);  // bytes in memory (fuzz targets)
//   t = rehab::io::conform_trial(std::move(t), options);                // what load_trial adds: checks, rate
//
// The parse_* functions are the readers themselves: the read_* ones only read the file's bytes first.
// `source_name` starts every error message, as the path does for the read_* ones.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <map>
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

// Named 3-D points of a C3D file (markers, Plug-in Gait segment points such as PELO/PELA/PELL/PELP, model
// outputs), in the file's units, NaN where the residual marks a gap. A missing label is an InputError
// naming the file and listing its points.
struct C3dPoints {
  double rate_hz = 0.0;
  std::size_t frames = 0;
  std::map<std::string, std::vector<Eigen::Vector3d>> xyz;  // label as asked for -> one per frame
};
C3dPoints read_c3d_points(const std::string& path, const std::vector<std::string>& labels);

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
