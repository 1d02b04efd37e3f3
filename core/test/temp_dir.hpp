// A temp folder private to this test process. ctest runs each gtest case as its own process, two at a
// time, so fixed names under /tmp would collide between cases; the folder is removed at exit.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace rehab::test {

inline const std::string& process_temp_dir() {
  struct Folder {
    std::filesystem::path path;
    Folder() {
      path = std::filesystem::path(::testing::TempDir()) / ("rehab_test_" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Folder() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Folder folder;
  static const std::string with_slash = folder.path.string() + "/";
  return with_slash;
}

}  // namespace rehab::test
