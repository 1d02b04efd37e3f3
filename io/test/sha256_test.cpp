#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "../../core/test/temp_dir.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/load.hpp"

namespace rehab::io {
namespace {

// Vectors from the NIST "Examples with intermediate values" for SHA-256 (FIPS 180-4).
TEST(Sha256, EmptyMessage) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Sha256, Abc) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, TwoBlockMessage) {
  // 448 bits: the padding no longer fits the first block.
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(
      sha256_hex(
          "abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqrlmnopqrs"
          "mnopqrstnopqrstu"),
      "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
}

TEST(Sha256, MillionA) {
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, BinaryBytesAcrossChunks) {
  // All 256 byte values (NUL and high bytes included), 76800 bytes: more than one 64 KiB file chunk.
  std::string bytes;
  for (int repeat = 0; repeat < 300; ++repeat) {
    for (int b = 0; b < 256; ++b) bytes += static_cast<char>(b);
  }
  const std::string expected =
      "f8b0585eb91f58c007a5634362c9f90d8543822c113f702523bc7b73408a9392";  // python hashlib
  EXPECT_EQ(sha256_hex(bytes), expected);

  const std::filesystem::path path =
      std::filesystem::path(rehab::test::process_temp_dir()) / "sha256_binary.bin";
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(sha256_file(path.string()), expected);
  std::filesystem::remove(path);
}

TEST(Sha256, FileMatchesSha256sum) {
  // `sha256sum data/btkdata-pig/PiG_Motion-FlatFoot-Full.c3d`
  EXPECT_EQ(sha256_file(std::string(REHAB_DATA_DIR) + "/btkdata-pig/PiG_Motion-FlatFoot-Full.c3d"),
            "e0987bf422b3c2d31bfba88670d7ee885f8c21fe97809110ecaadf47e61f5722");
}

TEST(Sha256, MissingFileNamesPath) {
  try {
    sha256_file("/nonexistent/dir/trial.c3d");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/dir/trial.c3d: cannot open", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace rehab::io
