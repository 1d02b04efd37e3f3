#include "rehab/io/qmt_mat.hpp"

#include <gtest/gtest.h>
#include <matio.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "rehab/core/error.hpp"

namespace rehab::io {
namespace {

const std::string kBundled = std::string(REHAB_DATA_DIR) + "/imu/qmt/full_body_example_data.mat";

std::string temp_path(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("rehab_qmt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// A small file in the qmt layout, written with libmatio's own API, and the ways to break it.
struct Layout {
  std::size_t n = 20;
  std::vector<double> t;
  std::size_t acc_cols = 3;
  std::size_t quat_rows = 20;
  bool segment_is_struct = true;
  bool with_gyr = true;
  std::function<void(std::vector<double>& acc, std::vector<double>& gyr, std::vector<double>& quat)> edit;
};

matvar_t* matrix(const char* name, std::size_t rows, std::size_t cols, std::vector<double>& data) {
  std::size_t dims[2] = {rows, cols};
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), MAT_F_DONT_COPY_DATA);
}

void write_file(const std::string& path, Layout l) {
  if (l.t.empty()) {
    for (std::size_t k = 0; k < l.n; ++k) l.t.push_back(40.0 + 0.01 * static_cast<double>(k));
  }
  std::vector<double> acc(l.n * l.acc_cols, 0.0), gyr(l.n * 3, 0.01), quat(l.quat_rows * 4, 0.0);
  for (std::size_t k = 0; k < l.n; ++k) acc[k + 2 * l.n] = 9.81;  // column z
  for (std::size_t k = 0; k < l.quat_rows; ++k) quat[k] = 1.0;    // column w
  if (l.edit) l.edit(acc, gyr, quat);
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  matvar_t* t = matrix("t", l.t.size(), 1, l.t);
  ASSERT_EQ(Mat_VarWrite(mat, t, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(t);
  if (l.segment_is_struct) {
    const char* fields[3] = {"acc", "gyr", "quat"};
    std::size_t dims[2] = {1, 1};
    matvar_t* s = Mat_VarCreateStruct("hip", 2, dims, fields, 3);
    Mat_VarSetStructFieldByName(s, "acc", 0, matrix("acc", l.n, l.acc_cols, acc));
    if (l.with_gyr) Mat_VarSetStructFieldByName(s, "gyr", 0, matrix("gyr", l.n, 3, gyr));
    Mat_VarSetStructFieldByName(s, "quat", 0, matrix("quat", l.quat_rows, 4, quat));
    ASSERT_EQ(Mat_VarWrite(mat, s, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(s);
  } else {
    matvar_t* s = matrix("hip", l.n, 3, acc);
    ASSERT_EQ(Mat_VarWrite(mat, s, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(s);
  }
  Mat_Close(mat);
}

// The message of the InputError reading `path` throws ("" if none).
std::string error_of(const std::string& path, const std::vector<std::string>& segments = {"hip"}) {
  try {
    read_qmt_mat(path, segments);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(QmtMat, ReadsTheBundledRecording) {
  const QmtRecording rec = read_qmt_mat(kBundled, qmt_segment_names());
  ASSERT_EQ(rec.time_s.size(), 10000u);  // SOURCE.md: 100 s at 100 Hz, t = 40.00 .. 139.99 s
  EXPECT_NEAR(rec.time_s.front(), 40.0, 1e-9);
  EXPECT_NEAR(rec.time_s.back(), 139.99, 1e-6);
  EXPECT_NEAR(rec.rate_hz, 100.0, 1e-6);
  ASSERT_EQ(rec.segments.size(), 16u);
  for (const auto& [name, s] : rec.segments) {
    ASSERT_EQ(s.acc_m_s2.size(), 10000u) << name;
    ASSERT_EQ(s.orientation.size(), 10000u) << name;
    EXPECT_NEAR(s.orientation[5000].norm(), 1.0, 1e-12) << name;
  }
  // The six segments the rig reads stand still for the first 4 s (SOURCE.md): the accelerometer reads g
  // (within 0.3 m/s^2: the sensors are not recalibrated), the gyroscope little. Values of the file, row 201
  // of hip.acc (dumped with a few lines of plain libmatio C): 9.5610, 0.3928, 2.8025.
  EXPECT_NEAR(rec.segments.at("hip").acc_m_s2[200].x(), 9.5610, 1e-4);
  EXPECT_NEAR(rec.segments.at("hip").acc_m_s2[200].z(), 2.8025, 1e-4);
  EXPECT_NEAR(rec.segments.at("hip").orientation[200].w(), 0.1379, 1e-4);
  for (const char* name :
       {"upper_back", "upper_arm_right", "forearm_right", "hip", "upper_leg_left", "lower_leg_left"}) {
    const QmtSegment& s = rec.segments.at(name);
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    double max_rate = 0.0;
    for (std::size_t k = 0; k < 400; ++k) {
      acc += s.acc_m_s2[k] / 400.0;
      max_rate = std::max(max_rate, s.gyr_rad_s[k].norm());
    }
    EXPECT_NEAR(acc.norm(), 9.81, 0.3) << name;
    EXPECT_LT(max_rate, 0.2) << name;
  }
}

TEST(QmtMat, ReadsOnlyTheSegmentsAskedFor) {
  const QmtRecording rec = read_qmt_mat(kBundled, {"hip", "upper_back"});
  EXPECT_EQ(rec.segments.size(), 2u);
  EXPECT_EQ(rec.segments.count("hip"), 1u);
}

TEST(QmtMat, AWrittenFileReadsBack) {
  const std::string path = temp_path("good.mat");
  write_file(path, {});
  const QmtRecording rec = read_qmt_mat(path, {"hip"});
  EXPECT_NEAR(rec.rate_hz, 100.0, 1e-6);
  EXPECT_NEAR(rec.segments.at("hip").acc_m_s2[3].z(), 9.81, 1e-12);
  EXPECT_NEAR(rec.segments.at("hip").gyr_rad_s[3].x(), 0.01, 1e-12);
}

TEST(QmtMat, BadFilesNameTheFileAndTheVariable) {
  EXPECT_EQ(error_of(temp_path("absent.mat")), "'" + temp_path("absent.mat") + "': no such file");

  const std::string text = temp_path("text.mat");
  std::ofstream(text) << "not a MAT file\n";
  EXPECT_NE(error_of(text).find("not a MATLAB MAT file"), std::string::npos) << error_of(text);

  const std::string p = temp_path("bad.mat");
  auto expect = [&](const Layout& l, const std::string& needle,
                    const std::vector<std::string>& seg = {"hip"}) {
    write_file(p, l);
    const std::string e = error_of(p, seg);
    EXPECT_EQ(e.rfind("'" + p + "': variable '", 0), 0u) << e;
    EXPECT_NE(e.find(needle), std::string::npos) << "wanted '" << needle << "' in: " << e;
  };
  expect({}, "'upper_back' is missing", {"hip", "upper_back"});
  Layout not_struct;
  not_struct.segment_is_struct = false;
  expect(not_struct, "'hip': must be a 1 x 1 struct");
  Layout no_gyr;
  no_gyr.with_gyr = false;
  expect(no_gyr, "'hip.gyr': must be N x 3, is 0 x 0");  // the field exists, empty
  Layout wide_acc;
  wide_acc.acc_cols = 4;
  expect(wide_acc, "'hip.acc': must be N x 3, is 20 x 4");
  Layout short_quat;
  short_quat.quat_rows = 19;
  expect(short_quat, "'hip.quat': has 19 rows, t has 20");
  Layout nan_gyr;
  nan_gyr.edit = [](auto&, auto& gyr, auto&) { gyr[7] = std::numeric_limits<double>::quiet_NaN(); };
  expect(nan_gyr, "'hip.gyr': row 8 is not finite");
  Layout zero_quat;
  zero_quat.edit = [](auto&, auto&, auto& quat) { quat[4] = 0.0; };
  expect(zero_quat, "'hip.quat': row 5 has norm 0");
  Layout gap;
  gap.t = {0.0,  0.01, 0.02, 0.03, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10,
           0.11, 0.12, 0.13, 0.14, 0.15, 0.16, 0.17, 0.18, 0.19, 0.20};
  expect(gap, "'t': row 5 steps by 0.02");
  Layout backwards = gap;
  backwards.t[4] = 0.03;
  expect(backwards, "'t': row 5 does not increase");
  Layout few;
  few.n = 2;
  few.quat_rows = 2;
  expect(few, "'t': fewer than 3 samples");
}

}  // namespace
}  // namespace rehab::io
