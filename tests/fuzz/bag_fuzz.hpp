// A small bag (two topics, four messages) for the bag fuzz bodies and their seeds (bag_fuzz.cpp).
//   rehab::fuzz::write_sample_bag("/tmp/x/session");   // the folder must not exist
#pragma once

#include <string>

namespace rehab::fuzz {

void write_sample_bag(const std::string& dir);

}  // namespace rehab::fuzz
