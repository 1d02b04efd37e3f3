// plan_rig: every option goes to the component it names, every mistake is an InputError naming the option.
#include "rig_plan.hpp"

#include <gtest/gtest.h>

#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

const std::vector<std::string> kKnown = {"sensor_bridge", "mapper", "actuator_bridge", "calibration",
                                         "console"};

RigOptions three() {
  RigOptions o;
  o.components = {"sensor_bridge", "mapper", "actuator_bridge"};
  return o;
}

// The message of the InputError `f` throws (a test failure when it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(RigPlan, EachComponentGetsItsOwnParamsFileInStartOrder) {
  const std::vector<PlannedNode> plan = plan_rig(three(), kKnown, "/cfg");
  ASSERT_EQ(plan.size(), 3u);
  EXPECT_EQ(plan[0].name, "sensor_bridge");
  EXPECT_EQ(plan[1].name, "mapper");
  EXPECT_EQ(plan[2].name, "actuator_bridge");
  EXPECT_EQ(plan[0].command_line.params_file, "/cfg/sensor_bridge.params.yaml");
  EXPECT_EQ(plan[2].command_line.params_file, "/cfg/actuator_bridge.params.yaml");
  for (const PlannedNode& n : plan) {
    EXPECT_TRUE(n.command_line.overrides.empty());
    EXPECT_EQ(n.command_line.domain, -1);
  }
}

TEST(RigPlan, ParamsFilesAndOverridesGoToTheirComponentOnly) {
  RigOptions o = three();
  o.params_files = {"mapper=out/m.yaml"};
  o.params = {"mapper:model.file=out/model.yaml", "sensor_bridge:replay.speed=4", "mapper:mode=whole-cycle",
              "actuator_bridge:label=a=b"};  // a value may hold '=' and ':'
  o.domain = 17;
  o.secure_dir = "keys";
  const std::vector<PlannedNode> plan = plan_rig(o, kKnown, "/cfg");
  EXPECT_EQ(plan[1].command_line.params_file, "out/m.yaml");
  EXPECT_EQ(plan[0].command_line.params_file, "/cfg/sensor_bridge.params.yaml");
  EXPECT_EQ(plan[1].command_line.overrides,
            (std::vector<std::string>{"model.file=out/model.yaml", "mode=whole-cycle"}));
  EXPECT_EQ(plan[0].command_line.overrides, (std::vector<std::string>{"replay.speed=4"}));
  EXPECT_EQ(plan[2].command_line.overrides, (std::vector<std::string>{"label=a=b"}));
  for (const PlannedNode& n : plan) {
    EXPECT_EQ(n.command_line.domain, 17);
    EXPECT_EQ(n.command_line.secure_dir, "keys");
  }
}

TEST(RigPlan, NoComponentIsAnError) {
  EXPECT_NE(error_of([] { plan_rig(RigOptions{}, kKnown, "/cfg"); }).find("--component NAME"),
            std::string::npos);
}

TEST(RigPlan, AnUnknownComponentIsNamedWithTheKnownOnes) {
  RigOptions o = three();
  o.components.push_back("mappr");
  const std::string e = error_of([&] { plan_rig(o, kKnown, "/cfg"); });
  EXPECT_NE(e.find("'mappr'"), std::string::npos) << e;
  EXPECT_NE(e.find("console"), std::string::npos) << e;
}

TEST(RigPlan, AComponentTwiceIsAnError) {
  RigOptions o = three();
  o.components.push_back("mapper");
  EXPECT_NE(error_of([&] { plan_rig(o, kKnown, "/cfg"); }).find("given twice"), std::string::npos);
}

TEST(RigPlan, AParamWithoutItsComponentOrForAnotherIsAnError) {
  for (const std::string bad :
       {"model.file=x", ":model.file=x", "console:listen.port=1", "mapper:", "mapper:=3"}) {
    RigOptions o = three();
    o.params = {bad};
    const std::string e = error_of([&] { plan_rig(o, kKnown, "/cfg"); });
    EXPECT_NE(e.find("--param '" + bad + "'"), std::string::npos) << bad << ": " << e;
  }
}

TEST(RigPlan, AParamsFileWithoutItsComponentTwiceOrEmptyIsAnError) {
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"out/m.yaml"},
                                              {"calibration=c.yaml"},
                                              {"mapper="},
                                              {"mapper=a", "mapper=b"}}) {
    RigOptions o = three();
    o.params_files = bad;
    const std::string e = error_of([&] { plan_rig(o, kKnown, "/cfg"); });
    EXPECT_NE(e.find("--params-file '"), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace rehab::components
