// Who may publish and subscribe which topic on a secure rig: the one table of the rig's access rules
// (docs/DEPLOYMENT.md "Who may do what" is this table in prose), and the governance and permissions XML
// documents generated from it (`rehab keys init|issue` sign them).
//
//   const rehab::security::IdentityRule* r = rehab::security::find_identity("mapper");
//   std::string xml = rehab::security::permissions_xml(*r, "CN=mapper", not_before, not_after);
#pragma once

#include <ctime>
#include <string>
#include <vector>

namespace rehab::security {

struct IdentityRule {
  std::string name;                    // identity name: a component's node name, or a tool's role
  std::string what;                    // who runs with it
  std::vector<std::string> publish;    // DDS topic names
  std::vector<std::string> subscribe;  // DDS topic names
};

// Every identity a rig's keys can be issued for, in the order `rehab keys` lists them.
const std::vector<IdentityRule>& identity_rules();
// nullptr when `name` is not in the table.
const IdentityRule* find_identity(const std::string& name);
// "sensor_bridge, mapper, ..." for error messages.
std::string identity_names();

// The signed governance's content: every rig topic's data and metadata encrypted, discovery, liveliness and
// whole RTPS messages encrypted, unauthenticated participants refused, join access control on, every DDS
// domain id (0-232).
std::string governance_xml();

// The permissions of `rule` for the certificate subject `subject` ("CN=mapper"), valid from `not_before` to
// `not_after` (UTC), every DDS domain id; everything not allowed is denied.
std::string permissions_xml(const IdentityRule& rule, const std::string& subject, std::time_t not_before,
                            std::time_t not_after);

// "2026-12-16T19:00:00" (UTC), as DDS-Security XML writes times.
std::string xml_time(std::time_t t);

}  // namespace rehab::security
