#include "participant_network.hpp"

#include <arpa/inet.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include <cstdlib>
#include <memory>
#include <sstream>

#include "rehab/core/error.hpp"

namespace rehab::components {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;

namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, separator)) out.push_back(item);
  if (!text.empty() && text.back() == separator) out.emplace_back();
  return out;
}

bool is_ipv4(const std::string& address) {
  in_addr parsed{};
  return inet_pton(AF_INET, address.c_str(), &parsed) == 1;
}

// Empty items keep their place: in a server list the position is the server id.
std::string joined(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? separator : "") + items[i];
  return out;
}

}  // namespace

int parse_domain_id(const std::string& text, const std::string& where) {
  std::size_t used = 0;
  int id = -1;
  try {
    id = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || id < 0 || id > 232)
    throw InputError(where + " '" + text + "' is not a DDS domain id (a whole number 0-232)");
  return id;
}

std::optional<int> ros_domain_id() {
  const char* v = std::getenv("ROS_DOMAIN_ID");
  if (v == nullptr || *v == '\0') return std::nullopt;
  return parse_domain_id(v, "environment variable ROS_DOMAIN_ID");
}

void parse_network_settings(const std::string& interfaces, const std::string& interfaces_name,
                            const std::string& discovery_servers, const std::string& discovery_servers_name,
                            ParticipantSettings& settings) {
  settings.interfaces.clear();
  if (!interfaces.empty())
    for (const std::string& a : split(interfaces, ',')) {
      require(is_ipv4(a), interfaces_name + ": '" + a +
                              "' is not an IPv4 address (a comma-separated list of this host's addresses)");
      settings.interfaces.push_back(a);
    }
  settings.discovery_servers.clear();
  if (discovery_servers.empty()) return;
  bool any = false;
  for (const std::string& s : split(discovery_servers, ';')) {
    settings.discovery_servers.push_back(s);
    if (s.empty()) continue;  // no server of this id: the next one keeps its position
    any = true;
    const auto colon = s.rfind(':');
    const std::string address = s.substr(0, colon);
    const std::string port = colon == std::string::npos ? "" : s.substr(colon + 1);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    require(
        colon != std::string::npos && is_ipv4(address) && !port.empty() && *end == '\0' && p > 0 && p < 65536,
        discovery_servers_name + ": '" + s +
            "' is not IPv4:port (a ';'-separated list, the position is the server id, e.g. "
            "10.0.0.1:11811;10.0.0.3:11811)");
  }
  require(any, discovery_servers_name + ": '" + discovery_servers + "' names no server");
}

std::string describe(const ParticipantSettings& settings) {
  std::string out;
  if (!settings.interfaces.empty()) out += ", interfaces " + joined(settings.interfaces, ",");
  if (!settings.discovery_servers.empty())
    out += ", discovery servers " + joined(settings.discovery_servers, ";");
  if (!settings.secure_dir.empty())
    out += ", secure as " + settings.identity + " (keys " + settings.secure_dir + ")";
  return out;
}

void apply_network_settings(const ParticipantSettings& settings, const std::string& profile,
                            dds::DomainParticipantQos& qos) {
  auto& builtin = qos.wire_protocol().builtin;
  if (!settings.interfaces.empty()) {
    const std::string what = "dds.interfaces (" + joined(settings.interfaces, ",") +
                             ") with participant profile '" + profile + "'";
    require(!qos.transport().use_builtin_transports,
            what +
                ": the profile uses Fast DDS's builtin transports, whose shared memory would bypass an "
                "allow-list; use a UDP-only profile (rehab_lan, rehab_lan_ds)");
    require(builtin.metatrafficUnicastLocatorList.empty() &&
                qos.wire_protocol().default_unicast_locator_list.empty(),
            what + ": the profile fixes its own addresses; use rehab_lan or rehab_lan_ds across hosts");
    bool any_udp = false;
    for (auto& transport : qos.transport().user_transports) {
      const auto* udp = dynamic_cast<const rtps::UDPv4TransportDescriptor*>(transport.get());
      require(udp != nullptr, what +
                                  ": the profile has a transport that is not UDPv4; an allow-list needs "
                                  "UDP-only transports");
      // A copy: the parsed profile's descriptor is shared by every participant made from it.
      auto restricted = std::make_shared<rtps::UDPv4TransportDescriptor>(*udp);
      restricted->interfaceWhiteList = settings.interfaces;
      transport = restricted;
      any_udp = true;
    }
    require(any_udp, what + ": the profile has no UDPv4 transport to restrict");
  }
  const bool client =
      builtin.discovery_config.discoveryProtocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT ||
      builtin.discovery_config.discoveryProtocol ==
          eprosima::fastrtps::rtps::DiscoveryProtocol_t::SUPER_CLIENT;
  if (!settings.discovery_servers.empty()) {
    require(client, "dds.discovery_servers (" + joined(settings.discovery_servers, ";") +
                        ") with participant profile '" + profile +
                        "': the profile does not discover through servers; use rehab_lan_ds");
    rtps::RemoteServerList_t servers;
    // Fast DDS's own reader of the ROS_DISCOVERY_SERVER syntax: the position gives each server's GUID prefix,
    // the one `fastdds discovery -i ID` uses.
    require(rtps::load_environment_server_info(joined(settings.discovery_servers, ";"), servers),
            "dds.discovery_servers: Fast DDS cannot read '" + joined(settings.discovery_servers, ";") + "'");
    builtin.discovery_config.m_DiscoveryServers = servers;
  }
  require(!client || !builtin.discovery_config.m_DiscoveryServers.empty(),
          "participant profile '" + profile +
              "' discovers through discovery servers: set dds.discovery_servers (e.g. "
              "10.0.0.1:11811;10.0.0.3:11811, or --discovery-servers for a rehab tool)");
}

}  // namespace rehab::components
