#include "rehab/io/load.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "rehab/core/error.hpp"
#include "rehab/core/resample.hpp"
#include "rehab/io/formats.hpp"

namespace rehab::io {

namespace {

std::string lower_case_extension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

std::string extension_list() {
  std::string list;
  for (const std::string& extension : supported_extensions()) list += (list.empty() ? "" : " ") + extension;
  return list;
}

// Checked here once, so every reader can assume a readable regular file and the message is the same
// whatever the format.
void require_readable_file(const std::string& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  require(!error && std::filesystem::exists(status),
          path + ": cannot open file (" + (error ? error.message() : std::string("no such file")) + ")");
  require(std::filesystem::is_regular_file(status), path + ": cannot open file (not a regular file)");
  std::ifstream probe(path, std::ios::binary);
  require(probe.is_open(), path + ": cannot open file (" + std::strerror(errno) + ")");
}

Trial read_by_extension(const std::string& path, const std::string& extension, const LoadOptions& options) {
  if (extension == ".c3d") return read_c3d(path, options);
  if (extension == ".bvh") return read_bvh(path, options);
  if (extension == ".amc") return read_amc(path, options);
  return read_canonical_csv(path, options);
}

}  // namespace

const std::vector<std::string>& supported_extensions() {
  static const std::vector<std::string> extensions = {".c3d", ".bvh", ".amc", ".csv"};
  return extensions;
}

Trial load_trial(const std::string& path, const LoadOptions& options) {
  const std::string extension = lower_case_extension(path);
  const auto& supported = supported_extensions();
  require(std::find(supported.begin(), supported.end(), extension) != supported.end(),
          path + ": unknown file extension '" + extension + "'; supported: " + extension_list());
  require_readable_file(path);

  return conform_trial(read_by_extension(path, extension, options), options);
}

Trial conform_trial(Trial trial, const LoadOptions& options) {
  validate(trial);
  if (options.rate_hz != 0.0 && options.rate_hz != trial.rate_hz) {
    trial = resample(trial, options.rate_hz);
    validate(trial);
  }
  return trial;
}

}  // namespace rehab::io
