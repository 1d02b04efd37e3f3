// The model the actuator-path tests drive the rig with: calibrated on the first seven Bandai normal walks
// (bandai(8), the walk they replay, is not among them).
//
//   const fs::path model = rehab::components::dds_test::seven_walk_model(dir / "model.yaml");
#pragma once

#include <filesystem>
#include <vector>

#include "harness.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"

namespace rehab::components::dds_test {

inline std::filesystem::path seven_walk_model(const std::filesystem::path& file) {
  std::vector<Trial> calib;
  for (int i = 1; i <= 7; ++i) calib.push_back(io::load_trial(bandai(i), io::LoadOptions{}));
  io::save_model(calibration::calibrate(calib, MethodParams{}).model, file.string());
  return file;
}

}  // namespace rehab::components::dds_test
