// A small bag (two topics, four messages) for the bag fuzz bodies and their seeds (bag_fuzz.cpp): sqlite3, or
// MCAP (lz4 chunks, the angle unit marker).
//   rehab::fuzz::write_sample_bag("/tmp/x/session", /*mcap=*/false);   // the folder must not exist
#pragma once

#include <string>

namespace rehab::fuzz {

void write_sample_bag(const std::string& dir, bool mcap);
// The seed of the imu_bag body: six sensor_msgs/msg/Imu topics, 60 samples (imu_bag_fuzz.cpp).
void write_sample_imu_bag(const std::string& dir);

}  // namespace rehab::fuzz
