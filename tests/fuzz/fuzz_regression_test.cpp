// Every input a fuzzer found a bug with (regressions/<body>/, committed small) runs through its fuzz body:
// the bug stays fixed under any compiler, without libFuzzer (tools/rig test). An out-of-memory finding
// (libFuzzer's -rss_limit_mb) stays fixed too: this binary replaces the global operator new to record the
// largest single allocation, and no finding may ask for more than kMostOneInputMayAllocate.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>

#include "../../core/test/largest_allocation.hpp"
#include "fuzz_bodies.hpp"

namespace rehab::fuzz {
namespace {

namespace fs = std::filesystem;

// A committed finding is a few kB; what such a file can legitimately decode to stays far below this
// (docs/FORMATS.md "Sizes a file states"), and the MCAP finding asked for 2,113,929,388 bytes.
constexpr std::size_t kMostOneInputMayAllocate = 256u << 20;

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
      const std::string input = read_file(entry.path());
      g_largest_allocation = 0;
      EXPECT_EQ(body.run(input), "") << entry.path();
      EXPECT_LT(g_largest_allocation.load(), kMostOneInputMayAllocate)
          << entry.path() << " (" << input.size() << " bytes) made one allocation of "
          << g_largest_allocation.load() << " bytes";
      ++count;
    }
  }
  EXPECT_GT(count, 0u);
}

}  // namespace
}  // namespace rehab::fuzz
