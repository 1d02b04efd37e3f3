#include "fuzz_bodies.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace rehab::fuzz {

const std::vector<FuzzBody>& fuzz_bodies() {
  static const std::vector<FuzzBody> bodies = {
      {"c3d", fuzz_c3d},
      {"bvh", fuzz_bvh},
      {"asf_amc", fuzz_asf_amc},
      {"csv", fuzz_csv},
      {"model_yaml", fuzz_model_yaml},
      {"params_yaml", fuzz_params_yaml},
      {"launch_yaml", fuzz_launch_yaml},
      {"bag_metadata", fuzz_bag_metadata},
      {"bag_database", fuzz_bag_database},
      {"bag_mcap", fuzz_bag_mcap},
      {"udp_datagram", fuzz_udp_datagram},
      {"mvn_datagram", fuzz_mvn_datagram},
      {"can_frames", fuzz_can_frames},
      {"imu_bag", fuzz_imu_bag},
  };
  return bodies;
}

const FuzzBody* find_body(std::string_view name) {
  for (const FuzzBody& body : fuzz_bodies())
    if (name == body.name) return &body;
  return nullptr;
}

std::string scratch_path(const std::string& what) {
  const char* fixed = std::getenv("REHAB_FUZZ_SCRATCH");
  if (fixed != nullptr && *fixed != '\0') return (std::filesystem::path(fixed) / what).string();
  return (std::filesystem::temp_directory_path() / ("rehab-fuzz-" + what + "-" + std::to_string(getpid())))
      .string();
}

std::string message_names_source(const std::string& message, const std::string& source) {
  if (message.compare(0, source.size(), source) == 0) return "";
  return "InputError does not start with the input's name '" + source + "': " + message.substr(0, 300);
}

}  // namespace rehab::fuzz
