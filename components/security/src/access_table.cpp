#include "rehab/security/access_table.hpp"

#include <sstream>

#include "rehab/components/topics.hpp"

namespace rehab::security {

namespace t = rehab::components::topics;
namespace b = rehab::components::bench_topics;

namespace {

std::vector<std::string> all_rig_topics() {
  std::vector<std::string> names;
  for (const auto& rt : rehab::components::rig_topics()) names.push_back(rt.spec->name);
  return names;
}

void topic_list(std::ostringstream& x, const char* tag, const std::vector<std::string>& topics) {
  if (topics.empty()) return;
  x << "        <" << tag << ">\n          <topics>\n";
  for (const std::string& name : topics) x << "            <topic>" << name << "</topic>\n";
  x << "          </topics>\n        </" << tag << ">\n";
}

}  // namespace

const std::vector<IdentityRule>& identity_rules() {
  // Diagnostics: every component publishes its own status on the one rt/diagnostics topic (DDS permissions
  // are per topic, so which node a status names is not checked). Every component takes lifecycle commands.
  static const std::vector<IdentityRule> rules{
      {"sensor_bridge",
       "rehab-sensor-bridge",
       {t::kArmJointStates.name, t::kLegJointStates.name, t::kHealthyJointStates.name, t::kDiagnostics.name},
       {t::kLifecycleCommand.name}},
      {"mapper",
       "rehab-mapper",
       {t::kLegSetpoints.name, t::kRestoredCycle.name, t::kDiagnostics.name},
       {t::kArmJointStates.name, t::kCalibrationModel.name, t::kLifecycleCommand.name}},
      {"calibration",
       "rehab-calibration",
       {t::kCalibrationModel.name, t::kDiagnostics.name},
       {t::kArmJointStates.name, t::kLegJointStates.name, t::kHealthyJointStates.name,
        t::kLifecycleCommand.name}},
      {"actuator_bridge",
       "rehab-actuator-bridge",
       {t::kActuatorJointStates.name, t::kActuatorSafety.name, t::kDiagnostics.name},
       {t::kLegSetpoints.name, t::kLifecycleCommand.name}},
      {"recorder", "rehab record (reads every rig topic, writes none)", {}, all_rig_topics()},
      {"operator",
       "rehab lifecycle, estop, rearm, topic, launch (commands and E-stop; reads every rig topic)",
       {t::kLifecycleCommand.name},
       all_rig_topics()},
      // The operator console: the operator's commands (E-stop, re-arm, sessions, lifecycle) from the page,
      // its own status; it reads every rig topic for the page and Foxglove clients.
      {"console",
       "rehab-console (the operator page and Foxglove WebSocket; commands and E-stop; reads every rig topic)",
       {t::kLifecycleCommand.name, t::kDiagnostics.name},
       all_rig_topics()},
      {"discovery_server",
       "rehab discovery-server (discovery only: it publishes and reads no topic)",
       {},
       {}},
      {"bench",
       "rehab-dds-pingpong (tools/bench: its own two topics, none of the rig's)",
       {b::kPing.name, b::kPong.name},
       {b::kPing.name, b::kPong.name}},
  };
  return rules;
}

const IdentityRule* find_identity(const std::string& name) {
  for (const IdentityRule& r : identity_rules())
    if (r.name == name) return &r;
  return nullptr;
}

std::string identity_names() {
  std::string s;
  for (const IdentityRule& r : identity_rules()) s += (s.empty() ? "" : ", ") + r.name;
  return s;
}

std::string xml_time(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string governance_xml() {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
       "<!-- rehab-rig domain governance, written by `rehab keys init` (docs/DEPLOYMENT.md) -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
       "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_governance.xsd\">\n"
       "  <domain_access_rules>\n"
       "    <domain_rule>\n"
       "      <domains><id_range><min>0</min><max>232</max></id_range></domains>\n"
       "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>\n"
       "      <topic_access_rules>\n"
       "        <topic_rule>\n"
       "          <topic_expression>*</topic_expression>\n"
       "          <enable_discovery_protection>true</enable_discovery_protection>\n"
       "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
       "          <enable_read_access_control>true</enable_read_access_control>\n"
       "          <enable_write_access_control>true</enable_write_access_control>\n"
       "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
       "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
       "        </topic_rule>\n"
       "      </topic_access_rules>\n"
       "    </domain_rule>\n"
       "  </domain_access_rules>\n"
       "</dds>\n";
  return x.str();
}

std::string permissions_xml(const IdentityRule& rule, const std::string& subject, std::time_t not_before,
                            std::time_t not_after) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
       "<!-- rehab-rig permissions of '"
    << rule.name
    << "', written by `rehab keys issue` from the access table "
       "(components/security/src/access_table.cpp) -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
       "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_permissions.xsd\">\n"
       "  <permissions>\n"
       "    <grant name=\"rehab_"
    << rule.name << "\">\n      <subject_name>" << subject
    << "</subject_name>\n"
       "      <validity>\n        <not_before>"
    << xml_time(not_before) << "</not_before>\n        <not_after>" << xml_time(not_after)
    << "</not_after>\n      </validity>\n"
       "      <allow_rule>\n"
       "        <domains><id_range><min>0</min><max>232</max></id_range></domains>\n";
  topic_list(x, "publish", rule.publish);
  topic_list(x, "subscribe", rule.subscribe);
  x << "      </allow_rule>\n"
       "      <default>DENY</default>\n"
       "    </grant>\n"
       "  </permissions>\n"
       "</dds>\n";
  return x.str();
}

}  // namespace rehab::security
