#include <gtest/gtest.h>
#include <algorithm>
#include <iostream>
#include "rehab/io/formats.hpp"
namespace rehab::io { namespace {
TEST(AmcDebug, Print) {
  for (Side s : {Side::kRightArmLeftLeg, Side::kLeftArmRightLeg}) {
  LoadOptions o; o.side = s;
  Trial t = read_amc(std::string(REHAB_DATA_DIR) + "/cmu-gpmat/35_01.amc", o);
  std::cout << t.size() << " " << t.rate_hz << "\n";
  for (auto& a : t.angles_deg) { auto [mn, mx] = std::minmax_element(a.begin(), a.end()); std::cout << *mn << " @" << (mn - a.begin()) << " .. " << *mx << " @" << (mx-a.begin()) << "\n"; }
  }
}
}}
