// The real qmt recording (data/imu/qmt) through the rig's IMU path, end to end with the CLI:
// `rehab imu import-qmt` -> `imu calibrate --from-walk` -> `imu angles --from-s 56` (the walk) -> canonical
// CSV; the four angles must lie in the ranges of normal gait and the mapper's own cycle segmentation
// (extract_cycles, as rehab calibrate and the OnlineMapper cut cycles) must find the gait cycles in them.
// No optical reference exists for this recording: plausibility, not accuracy (docs/IMU.md).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/cycles.hpp"
#include "rehab/io/load.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kBin = std::string(REHAB_BIN_DIR) + "/rehab";
const std::string kQmt = std::string(REHAB_DATA_DIR) + "/imu/qmt/full_body_example_data.mat";

int run(const std::string& args, std::string* out) {
  FILE* pipe = ::popen((kBin + " " + args + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) *out += buf.data();
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

double percentile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  const auto at = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(at), v.end());
  return v[at];
}

TEST(ImuQmt, TheRealRecordingGivesPlausibleGaitAnglesAndCycles) {
  const fs::path dir = fs::temp_directory_path() / ("rehab_imu_qmt_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bag = (dir / "bag").string(), cal = (dir / "cal.yaml").string(),
                    csv = (dir / "walk.csv").string();
  std::string out;
  ASSERT_EQ(run("imu import-qmt " + kQmt + " -o " + bag + " --start-ns 1700000000000000000", &out), 0) << out;
  // The upper arm's gyroscope spreads 2.4 deg/s RMS while standing (the default limit, 1, refuses it).
  ASSERT_EQ(run("imu calibrate " + bag + " -o " + cal + " --from-walk --max-static-gyro-rms-dps 3", &out), 0)
      << out;
  ASSERT_EQ(run("imu angles " + bag + " --calibration " + cal + " -o " + csv + " --from-s 56", &out), 0)
      << out;
  const rehab::Trial walk = rehab::io::load_trial(csv, {});
  fs::remove_all(dir);
  ASSERT_GT(walk.size(), 4000u);  // 56 .. 100 s at 100 Hz

  // Normal gait (docs/ANGLES.md's definitions; Perry & Burnfield, Winter): shoulder about -25..+20 deg,
  // elbow 5..45, hip -20..+35, knee 0..70 at a walk. The 5th and 95th percentiles must lie within these
  // widened by 10 deg, and each joint must move (its 5-95 % range at least the given span).
  struct Bound {
    double low, high, span;
  };
  const std::array<Bound, 4> bounds = {{{-35, 30, 10}, {-5, 55, 15}, {-30, 45, 30}, {-10, 80, 40}}};
  for (std::size_t c = 0; c < rehab::kChannelCount; ++c) {
    const double p5 = percentile(walk.angles_deg[c], 0.05), p95 = percentile(walk.angles_deg[c], 0.95);
    std::printf("%-22s p5 %6.1f  p95 %6.1f deg\n", rehab::kChannelNames[c], p5, p95);
    EXPECT_GT(p5, bounds[c].low) << rehab::kChannelNames[c];
    EXPECT_LT(p95, bounds[c].high) << rehab::kChannelNames[c];
    EXPECT_GT(p95 - p5, bounds[c].span) << rehab::kChannelNames[c];
  }
  // The mapper's segmentation: cycles from the shoulder, accepted where the leg is whole too. 44 s of
  // walking at about 1.1 s a cycle is about 40 cycles.
  const rehab::calibration::Result r = rehab::calibration::calibrate({walk}, rehab::MethodParams{});
  std::size_t accepted = 0;
  double duration = 0.0;
  for (const rehab::CycleRecord& c : rehab::extract_cycles(walk, r.model.params, r.model.rate_bounds, true)) {
    if (c.span.reject != rehab::CycleReject::kNone) continue;
    ++accepted;
    duration += c.span.duration();
  }
  std::printf("accepted cycles %zu, mean %.2f s\n", accepted, duration / static_cast<double>(accepted));
  EXPECT_GE(accepted, 20u);
  EXPECT_GT(duration / static_cast<double>(accepted), 0.8);
  EXPECT_LT(duration / static_cast<double>(accepted), 1.6);
}

}  // namespace
