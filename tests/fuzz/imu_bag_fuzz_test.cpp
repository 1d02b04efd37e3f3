// The imu_bag fuzz body on its seed (a small synthetic IMU bag, as make_seeds.cpp writes it), on cuts of it
// and on bytes that are no database: the invariants hold ("" from the body) for each.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "bag_fuzz.hpp"
#include "fuzz_bodies.hpp"

namespace rehab::fuzz {
namespace {

TEST(ImuBagFuzz, TheSeedItsCutsAndGarbageKeepTheInvariants) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("rehab_imu_bag_fuzz_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  write_sample_imu_bag((dir / "imu").string());
  std::ifstream in(dir / "imu" / "imu_0.db3", std::ios::binary);
  const std::string db((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove_all(dir);
  ASSERT_GT(db.size(), 4096u);
  EXPECT_EQ(fuzz_imu_bag(db), "");
  for (std::size_t cut : {db.size() / 2, db.size() / 4, std::size_t{100}, std::size_t{0}})
    EXPECT_EQ(fuzz_imu_bag(db.substr(0, cut)), "") << cut;
  std::string damaged = db;
  for (std::size_t k = db.size() / 2; k < db.size(); k += 97)
    damaged[k] = static_cast<char>(damaged[k] ^ 0x5a);
  EXPECT_EQ(fuzz_imu_bag(damaged), "");
  EXPECT_EQ(fuzz_imu_bag("not a database"), "");
}

}  // namespace
}  // namespace rehab::fuzz
