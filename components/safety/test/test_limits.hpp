// The joint limits of the safety unit tests: fixed here, so that a change of the rig's file
// (components/config/joint_limits.yaml) does not change what these tests prove.
#pragma once

#include "rehab/safety/joint_limits.hpp"

namespace rehab::safety::test {

inline JointLimitSet test_limits() {
  JointLimitSet l;
  l[kHip] = {-30.0, 60.0, 2.0, 400.0, 6000.0, 400000.0};
  l[kKnee] = {-5.0, 80.0, 2.0, 600.0, 10000.0, 600000.0};
  return l;
}

}  // namespace rehab::safety::test
