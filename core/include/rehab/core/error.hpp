// Errors for bad user input, in the Drake style: a check that throws with a message naming what was wrong.
//
//   rehab::require(rate_hz > 0, "trial '" + name + "': rate_hz must be > 0, got " + std::to_string(rate_hz));
//
// Anything a user can get wrong (files, fields, parameters) raises InputError; the CLI turns it into a
// one-line message and a non-zero exit. Code on the real-time path (OnlineMapper::push) never throws:
// it reports through its return value.
#pragma once

#include <stdexcept>
#include <string>

namespace rehab {

class InputError final : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

inline void require(bool condition, const std::string& message) {
  if (!condition) throw InputError(message);
}

}  // namespace rehab
