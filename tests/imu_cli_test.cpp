// End-to-end: `rehab imu synth`, `imu calibrate`, `imu angles` on a bundled BVH walk, and the clear errors
// of a missing or stale calibration and of a bag without the N-pose (docs/IMU.md).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "rehab/io/load.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kBin = std::string(REHAB_BIN_DIR) + "/rehab";
const std::string kWalk = std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_youthful_002.bvh";

struct Result {
  int code = -1;
  std::string out;
};

Result run(const std::string& args) {
  Result r;
  FILE* pipe = ::popen((kBin + " " + args + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) r.out += buf.data();
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class ImuCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rehab_imu_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string p(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(ImuCli, SynthCalibrateAnglesGiveTheWalksAngles) {
  Result r = run("imu synth " + kWalk + " -o " + p("bag") + " --truth " + p("truth.csv") +
                 " --start-ns 1700000000000000000");
  ASSERT_EQ(r.code, 0) << r.out;
  r = run("imu calibrate " + p("bag") + " -o " + p("cal.yaml"));
  ASSERT_EQ(r.code, 0) << r.out;
  r = run("imu angles " + p("bag") + " --calibration " + p("cal.yaml") + " -o " + p("angles.csv"));
  ASSERT_EQ(r.code, 0) << r.out;
  const rehab::Trial imu = rehab::io::load_trial(p("angles.csv"), {});
  const rehab::Trial truth = rehab::io::load_trial(p("truth.csv"), {});
  // The truth starts where the walk does (its start_time_s in the bag's time).
  const auto offset = static_cast<std::size_t>(std::llround(truth.start_time_s * 100.0));
  ASSERT_GT(imu.size(), offset + truth.size() - 1);
  for (std::size_t c = 0; c < 2; ++c) {  // shoulder, elbow
    double sum = 0.0;
    for (std::size_t k = 0; k < truth.size(); ++k)
      sum += std::pow(imu.angles_deg[c][offset + k] - truth.angles_deg[c][k], 2);
    const double rmse = std::sqrt(sum / static_cast<double>(truth.size()));
    std::printf("%s RMSE %.2f deg\n", rehab::kChannelNames[c], rmse);
    EXPECT_LT(rmse, 2.0) << rehab::kChannelNames[c];
  }
}

TEST_F(ImuCli, WalkOnlyLeavesOutTheCalibrationProcedure) {
  ASSERT_EQ(run("imu synth " + kWalk + " -o " + p("bag") + " --truth " + p("truth.csv")).code, 0);
  ASSERT_EQ(run("imu calibrate " + p("bag") + " -o " + p("cal.yaml")).code, 0);
  const Result r = run("imu angles " + p("bag") + " --calibration " + p("cal.yaml") + " -o " + p("walk.csv") +
                       " --walk-only");
  ASSERT_EQ(r.code, 0) << r.out;
  const rehab::Trial walk = rehab::io::load_trial(p("walk.csv"), {});
  const rehab::Trial truth = rehab::io::load_trial(p("truth.csv"), {});
  // Walking is found where the thigh first turns fast: within the walk's first second.
  EXPECT_GE(walk.start_time_s, truth.start_time_s - 0.01);
  EXPECT_LT(walk.start_time_s, truth.start_time_s + 1.0);
  EXPECT_NEAR(walk.start_time_s + walk.duration_s(), truth.start_time_s + truth.duration_s(), 0.02);
}

TEST_F(ImuCli, MissingCalibrationIsAClearError) {
  ASSERT_EQ(run("imu synth " + kWalk + " -o " + p("bag")).code, 0);
  const Result r = run("imu angles " + p("bag") + " --calibration " + p("none.yaml") + " -o " + p("a.csv"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("none.yaml: no such calibration file"), std::string::npos) << r.out;
}

TEST_F(ImuCli, StaleCalibrationIsRefused) {
  ASSERT_EQ(run("imu synth " + kWalk + " -o " + p("old") + " --start-ns 1700000000000000000").code, 0);
  ASSERT_EQ(run("imu synth " + kWalk + " -o " + p("new") + " --start-ns 1700100000000000000").code,
            0);  // 27.8 h later
  ASSERT_EQ(run("imu calibrate " + p("old") + " -o " + p("cal.yaml")).code, 0);
  Result r = run("imu angles " + p("new") + " --calibration " + p("cal.yaml") + " -o " + p("a.csv"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("stale"), std::string::npos) << r.out;
  ASSERT_EQ(run("imu calibrate " + p("new") + " -o " + p("cal_new.yaml")).code, 0);
  r = run("imu angles " + p("old") + " --calibration " + p("cal_new.yaml") + " -o " + p("b.csv"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("applies to later recordings only"), std::string::npos) << r.out;
}

TEST_F(ImuCli, NotACalibrationFileIsRefused) {
  ASSERT_EQ(run("imu synth " + kWalk + " -o " + p("bag")).code, 0);
  {
    std::FILE* f = std::fopen(p("bad.yaml").c_str(), "w");
    std::fputs("format: rehab-model\n", f);
    std::fclose(f);
  }
  const Result r = run("imu angles " + p("bag") + " --calibration " + p("bad.yaml") + " -o " + p("a.csv"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("bad.yaml: format"), std::string::npos) << r.out;
}

TEST_F(ImuCli, BagOfAnotherKindIsRefusedNamingTheTopic) {
  ASSERT_EQ(run("imu synth " + kWalk + " -o " + p("bag") + " --side left-arm-right-leg").code, 0);
  const Result r = run("imu calibrate " + p("bag") + " -o " + p("cal.yaml"));  // default side: right arm
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no topic /rehab/imu/right_upper_arm/data_raw"), std::string::npos) << r.out;
}

}  // namespace

namespace {

const std::string kQmt = std::string(REHAB_DATA_DIR) + "/imu/qmt/full_body_example_data.mat";

// The real qmt recording (data/imu/qmt): imported into an IMU bag of the six sensors; at the default
// stillness limit the calibration refuses it, naming the sensor and the figure (the whole trip, with the
// limit raised, is tests/imu_qmt_test.cpp; docs/IMU.md "The real qmt recording").
TEST_F(ImuCli, TheQmtRecordingIsImportedAndTheDefaultStillnessLimitRefusesItsUpperArm) {
  Result r = run("imu import-qmt " + kQmt + " -o " + p("qmt") + " --start-ns 1700000000000000000");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("10000 samples of 6 IMUs at 100 Hz"), std::string::npos) << r.out;
  r = run("imu calibrate " + p("qmt") + " -o " + p("cal.yaml") + " --from-walk");
  EXPECT_EQ(r.code, 2) << r.out;  // the upper arm's sensor is noisier than 1 deg/s RMS while standing
  EXPECT_NE(r.out.find("sensor 'upper_arm': not still while standing (gyro spread 2.4 deg/s"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(p("cal.yaml")));
}

TEST_F(ImuCli, ImportQmtRefusesABadFileNamingIt) {
  std::FILE* f = std::fopen(p("bad.mat").c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a MAT file\n", f);
  std::fclose(f);
  const Result r = run("imu import-qmt " + p("bad.mat") + " -o " + p("bag"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("'" + p("bad.mat") + "': not a MATLAB MAT file"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(p("bag")));
}

}  // namespace

namespace {

// `imu drift` prints the four joints' figures; a window longer than half the run is refused.
TEST_F(ImuCli, DriftPrintsEveryJointAndRefusesABadWindow) {
  Result r = run("imu drift " + kWalk + " --duration 30 --window 10");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("30.0 s of walking"), std::string::npos) << r.out;
  for (const char* joint : {"shoulder", "elbow", "hip", "knee"})
    EXPECT_NE(r.out.find(std::string("\n") + joint), std::string::npos) << joint << "\n" << r.out;
  r = run("imu drift " + kWalk + " --duration 30 --window 20");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--window: must be > 0 and at most half of --duration"), std::string::npos) << r.out;
}

// `imu synth --loop-to` makes the walk at least that long (the procedure before it).
TEST_F(ImuCli, SynthLoopToLengthensTheWalk) {
  const Result r = run("imu synth " + kWalk + " -o " + p("bag") + " --loop-to 40 --truth " + p("truth.csv"));
  ASSERT_EQ(r.code, 0) << r.out;
  const rehab::Trial truth = rehab::io::load_trial(p("truth.csv"), {});
  EXPECT_GE(static_cast<double>(truth.size()) / 100.0, 40.0);
}

}  // namespace
