// Every input a fuzzer found a bug with (regressions/<body>/, committed small) runs through its fuzz body:
// the bug stays fixed under any compiler, without libFuzzer (tools/rig test).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz_bodies.hpp"

namespace rehab::fuzz {
namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(FuzzRegressions, EveryFolderIsABody) {
  for (const auto& entry : fs::directory_iterator(REHAB_FUZZ_REGRESSIONS_DIR))
    EXPECT_NE(find_body(entry.path().filename().string()), nullptr) << entry.path();
}

TEST(FuzzRegressions, EveryFindingHoldsTheInvariants) {
  std::size_t count = 0;
  for (const FuzzBody& body : fuzz_bodies()) {
    const fs::path dir = fs::path(REHAB_FUZZ_REGRESSIONS_DIR) / body.name;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      EXPECT_EQ(body.run(read_file(entry.path())), "") << entry.path();
      ++count;
    }
  }
  EXPECT_GT(count, 0u);
}

}  // namespace
}  // namespace rehab::fuzz
