// The InputError message `f` throws, or "" when it throws none: for the bag tests' checks of what an error
// names.
//   EXPECT_NE(rehab::bag::error_of([&] { BagReader r(dir); }).find("metadata.yaml"), std::string::npos);
#pragma once

#include <functional>
#include <string>

#include "rehab/core/error.hpp"

namespace rehab::bag {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace rehab::bag
