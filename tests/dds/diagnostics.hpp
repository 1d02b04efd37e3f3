// Reading the components' rt/diagnostics in the DDS integration tests (with harness.hpp's Collector).
//
//   Collector<diagnostic_msgs::msg::DiagnosticArray> diagnostics;   // filled by a Reader
//   std::string port = latest(diagnostics, "sensor_bridge")["udp_port"];
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "harness.hpp"

namespace rehab::components::dds_test {

// The latest value of every key of a node's diagnostics ("__message": the status message).
inline std::map<std::string, std::string> latest(Collector<diagnostic_msgs::msg::DiagnosticArray>& c,
                                                 const std::string& node, std::uint8_t* level = nullptr) {
  std::map<std::string, std::string> out;
  for (const auto& a : c.items())
    for (const auto& st : a.status())
      if (st.name() == "rehab/" + node) {
        out.clear();
        for (const auto& kv : st.values()) out[kv.key()] = kv.value();
        out["__message"] = st.message();
        if (level) *level = st.level();
      }
  return out;
}

}  // namespace rehab::components::dds_test
