// libmatio reader of the qmt full-body example layout (rehab/io/qmt_mat.hpp).
#include "rehab/io/qmt_mat.hpp"

#include <matio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rehab/core/error.hpp"

namespace rehab::io {

namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

// matio logs its own errors to stderr; ours say it instead (one line, naming file and variable).
void quiet_log(int, char*) {}

std::string where(const std::string& path, const std::string& variable) {
  return "'" + path + "': variable '" + variable + "'";
}

// A real double matrix rows x cols (cols fixed), column-major as MATLAB stores it. Returns the rows.
std::size_t check_matrix(const matvar_t* v, std::size_t cols, const std::string& path,
                         const std::string& name) {
  require(v->class_type == MAT_C_DOUBLE && v->isComplex == 0 && v->data != nullptr,
          where(path, name) + ": must be a real double matrix");
  require(v->rank == 2,
          where(path, name) + ": must be 2-dimensional, has " + std::to_string(v->rank) + " dimensions");
  require(v->dims[1] == cols, where(path, name) + ": must be N x " + std::to_string(cols) + ", is " +
                                  std::to_string(v->dims[0]) + " x " + std::to_string(v->dims[1]));
  require(v->nbytes == v->dims[0] * v->dims[1] * sizeof(double),
          where(path, name) + ": data size does not match its dimensions");
  return v->dims[0];
}

double at(const matvar_t* v, std::size_t row, std::size_t col) {
  return static_cast<const double*>(v->data)[row + col * v->dims[0]];
}

std::string row_label(std::size_t row) { return "row " + std::to_string(row + 1); }

}  // namespace

const std::vector<std::string>& qmt_segment_names() {
  static const std::vector<std::string> names = {"foot_left",
                                                 "lower_leg_left",
                                                 "upper_leg_left",
                                                 "foot_right",
                                                 "lower_leg_right",
                                                 "upper_leg_right",
                                                 "hip",
                                                 "lower_back",
                                                 "upper_back",
                                                 "head",
                                                 "hand_left",
                                                 "forearm_left",
                                                 "upper_arm_left",
                                                 "hand_right",
                                                 "forearm_right",
                                                 "upper_arm_right"};
  return names;
}

QmtRecording read_qmt_mat(const std::string& path, const std::vector<std::string>& segments) {
  require(std::filesystem::is_regular_file(path), "'" + path + "': no such file");
  Mat_LogInitFunc("rehab", quiet_log);
  const MatFile file(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  require(file != nullptr, "'" + path + "': not a MATLAB MAT file (libmatio cannot open it)");
  QmtRecording rec;
  rec.path = path;

  const MatVar t(Mat_VarRead(file.get(), "t"));
  require(t != nullptr, where(path, "t") + " is missing or unreadable");
  require(t->class_type == MAT_C_DOUBLE && t->isComplex == 0 && t->data != nullptr && t->rank == 2 &&
              (t->dims[0] == 1 || t->dims[1] == 1),
          where(path, "t") + ": must be a real double vector");
  const std::size_t n = t->dims[0] * t->dims[1];
  require(t->nbytes == n * sizeof(double), where(path, "t") + ": data size does not match its dimensions");
  require(n >= 3, where(path, "t") + ": fewer than 3 samples");
  rec.time_s.assign(static_cast<const double*>(t->data), static_cast<const double*>(t->data) + n);
  std::vector<double> steps;
  for (std::size_t k = 0; k < n; ++k) {
    require(std::isfinite(rec.time_s[k]), where(path, "t") + ": " + row_label(k) + " is not finite");
    if (k > 0) {
      const double step = rec.time_s[k] - rec.time_s[k - 1];
      require(step > 0.0, where(path, "t") + ": " + row_label(k) + " does not increase");
      steps.push_back(step);
    }
  }
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double dt = steps[steps.size() / 2];
  for (std::size_t k = 1; k < n; ++k) {
    const double step = rec.time_s[k] - rec.time_s[k - 1];
    // A dropped sample or a clock jump: the IMU path assumes one clock at a fixed rate.
    require(std::abs(step - dt) <= 0.05 * dt, where(path, "t") + ": " + row_label(k) + " steps by " +
                                                  std::to_string(step) + " s, the median step is " +
                                                  std::to_string(dt) + " s (not uniform)");
  }
  rec.rate_hz = 1.0 / dt;

  for (const std::string& name : segments) {
    const MatVar s(Mat_VarRead(file.get(), name.c_str()));
    require(s != nullptr, where(path, name) + " is missing or unreadable");
    require(s->class_type == MAT_C_STRUCT && s->rank == 2 && s->dims[0] == 1 && s->dims[1] == 1,
            where(path, name) + ": must be a 1 x 1 struct with fields acc, gyr, quat");
    QmtSegment seg;
    auto field = [&](const char* f, std::size_t cols) -> const matvar_t* {
      const std::string label = name + "." + f;
      // Owned by the struct variable: not freed here.
      const matvar_t* v = Mat_VarGetStructFieldByName(s.get(), f, 0);
      require(v != nullptr, where(path, label) + " is missing");
      const std::size_t rows = check_matrix(v, cols, path, label);
      require(rows == n,
              where(path, label) + ": has " + std::to_string(rows) + " rows, t has " + std::to_string(n));
      return v;
    };
    const matvar_t* acc = field("acc", 3);
    const matvar_t* gyr = field("gyr", 3);
    const matvar_t* quat = field("quat", 4);
    seg.acc_m_s2.resize(n);
    seg.gyr_rad_s.resize(n);
    seg.orientation.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      seg.acc_m_s2[k] = {at(acc, k, 0), at(acc, k, 1), at(acc, k, 2)};
      seg.gyr_rad_s[k] = {at(gyr, k, 0), at(gyr, k, 1), at(gyr, k, 2)};
      require(seg.acc_m_s2[k].allFinite(),
              where(path, name + ".acc") + ": " + row_label(k) + " is not finite");
      require(seg.gyr_rad_s[k].allFinite(),
              where(path, name + ".gyr") + ": " + row_label(k) + " is not finite");
      const Eigen::Quaterniond q(at(quat, k, 0), at(quat, k, 1), at(quat, k, 2), at(quat, k, 3));
      require(q.coeffs().allFinite(), where(path, name + ".quat") + ": " + row_label(k) + " is not finite");
      // Stored in single precision by many loggers and renormalised by none: 1 % is a corrupt value.
      require(std::abs(q.norm() - 1.0) <= 0.01, where(path, name + ".quat") + ": " + row_label(k) +
                                                    " has norm " + std::to_string(q.norm()) +
                                                    " (a unit quaternion w x y z is expected)");
      seg.orientation[k] = q.normalized();
    }
    rec.segments.emplace(name, std::move(seg));
  }
  return rec;
}

}  // namespace rehab::io
