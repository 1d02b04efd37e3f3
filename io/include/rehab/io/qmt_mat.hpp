// Reads the full-body IMU recording of the qmt toolbox's example (dlaidig/qmt, MIT licence;
// data/imu/qmt/SOURCE.md): a MATLAB 5.0 MAT file with `t` (N samples, seconds, uniform) and one struct per
// body segment (`hip`, `upper_back`, `upper_arm_right`, ...), each with the fields `acc` (N x 3, m/s^2),
// `gyr` (N x 3, rad/s) and `quat` (N x 4, w x y z: the sensor's own orientation, sensor to its z-up world).
// A lab's own recordings in this layout are read the same way. Read with libmatio (libmatio-dev).
//
//   rehab::io::QmtRecording rec = rehab::io::read_qmt_mat("data/imu/qmt/full_body_example_data.mat",
//                                                         {"upper_back", "hip", "upper_arm_right"});
//   const rehab::io::QmtSegment& hip = rec.segments.at("hip");   // hip.gyr_rad_s[k], hip.orientation[k]
//
// Errors (InputError) name the file and the variable: not a MAT file, a missing variable or field, a
// variable of the wrong class (not a double matrix, not a 1 x 1 struct), a wrong shape (`hip.gyr: must be
// N x 3`), fields or segments of different lengths, fewer than 3 samples, a time base that is not uniform
// or not increasing, a non-finite sample (the row named), a quaternion far from unit norm.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace rehab::io {

struct QmtSegment {
  std::vector<Eigen::Vector3d> acc_m_s2;
  std::vector<Eigen::Vector3d> gyr_rad_s;
  std::vector<Eigen::Quaterniond> orientation;  // normalised
};

struct QmtRecording {
  std::string path;
  double rate_hz = 0.0;                        // from the median step of `t`
  std::vector<double> time_s;                  // `t` as stored (the example's starts at 40 s)
  std::map<std::string, QmtSegment> segments;  // the ones asked for, by their variable name
};

// The sixteen segment structs of the qmt example, in the file's order.
const std::vector<std::string>& qmt_segment_names();

// Reads `t` and the named segment structs (every one must be present).
QmtRecording read_qmt_mat(const std::string& path, const std::vector<std::string>& segments);

}  // namespace rehab::io
