// ROS 2-style params files and --param overrides.
#include "rehab/components/params.hpp"

#include <gtest/gtest.h>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

const char* kFile = R"(
/**:
  ros__parameters:
    lifecycle:
      autostart: false
    shared: 1
mapper:
  ros__parameters:
    lifecycle:
      autostart: true
    model:
      file: out/model.yaml
    rate: 100.5
    count: 7
)";

TEST(Params, NodeEntryFlattensAndOverridesWildcard) {
  Params p = Params::from_yaml_text(kFile, "test.yaml", "mapper");
  EXPECT_TRUE(p.get_bool("lifecycle.autostart", false));
  EXPECT_EQ(p.get_string("model.file", ""), "out/model.yaml");
  EXPECT_EQ(p.get_double("rate", 0.0, 0.0, 1000.0), 100.5);
  EXPECT_EQ(p.get_int("count", 0, 0, 10), 7);
  EXPECT_EQ(p.get_int("shared", 0, 0, 10), 1);
  EXPECT_EQ(p.get_double("absent", 2.5, 0.0, 10.0), 2.5);
  EXPECT_NO_THROW(p.check_all_declared());
}

TEST(Params, OverridesWinAndAreChecked) {
  Params p = Params::from_yaml_text(kFile, "test.yaml", "mapper");
  p.set_override("rate=50");
  p.set_override("model.file=");
  EXPECT_EQ(p.get_double("rate", 0.0, 0.0, 1000.0), 50.0);
  EXPECT_EQ(p.get_string("model.file", "x"), "");
  p.set_override("count=11");
  EXPECT_THROW(p.get_int("count", 0, 0, 10), InputError);
  p.set_override("count=seven");
  EXPECT_THROW(p.get_int("count", 0, 0, 10), InputError);
  p.set_override("rate=nan");
  EXPECT_THROW(p.get_double("rate", 0.0, 0.0, 1000.0), InputError);
  p.set_override("lifecycle.autostart=maybe");
  EXPECT_THROW(p.get_bool("lifecycle.autostart", false), InputError);
  EXPECT_THROW(p.set_override("no_equals_sign"), InputError);
}

TEST(Params, UnknownNamesAreErrors) {
  Params p = Params::from_yaml_text(kFile, "test.yaml", "mapper");
  p.get_bool("lifecycle.autostart", false);
  p.set_override("typo.name=1");
  try {
    p.check_all_declared();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("typo.name (from --param)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.file (from test.yaml)"), std::string::npos) << e.what();
  }
}

TEST(Params, BadFiles) {
  EXPECT_THROW(Params::from_yaml_text("mapper: [1, 2", "bad.yaml", "mapper"), InputError);
  EXPECT_THROW(Params::from_yaml_text("other:\n  ros__parameters:\n    a: 1\n", "f.yaml", "mapper"),
               InputError);
  EXPECT_THROW(Params::from_yaml_text("mapper:\n  a: 1\n", "f.yaml", "mapper"), InputError);
  EXPECT_THROW(Params::from_yaml_text("mapper:\n  ros__parameters:\n    a: [1, 2]\n", "f.yaml", "mapper"),
               InputError);
  EXPECT_THROW(Params::from_yaml_file("/nonexistent/x.yaml", "mapper"), InputError);
}

}  // namespace
}  // namespace rehab::components
