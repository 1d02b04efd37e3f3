// The multi-host participant settings (participant_network.cpp): their text form, and how they are applied
// to the profiles of the one XML file, faults named by parameter and profile.
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <gtest/gtest.h>

#include <functional>

#include "rehab/components/dds.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

namespace rtps = eprosima::fastdds::rtps;

ParticipantSettings parsed(const std::string& interfaces, const std::string& servers) {
  ParticipantSettings s;
  parse_network_settings(interfaces, "dds.interfaces", servers, "dds.discovery_servers", s);
  return s;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

eprosima::fastdds::dds::DomainParticipantQos qos_of(const std::string& profile,
                                                    const ParticipantSettings& s) {
  load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  return participant_qos(profile, s, "rehab/test");
}

TEST(ParticipantNetwork, TextFormRoundTripsAndKeepsServerPositions) {
  const ParticipantSettings s = parsed("10.0.0.2,10.0.1.2", ";10.0.0.3:11811");
  EXPECT_EQ(s.interfaces, (std::vector<std::string>{"10.0.0.2", "10.0.1.2"}));
  EXPECT_EQ(s.discovery_servers, (std::vector<std::string>{"", "10.0.0.3:11811"}));
  EXPECT_EQ(describe(s), ", interfaces 10.0.0.2,10.0.1.2, discovery servers ;10.0.0.3:11811");
  EXPECT_TRUE(parsed("", "").interfaces.empty());
  EXPECT_EQ(describe(parsed("", "")), "");
}

TEST(ParticipantNetwork, MalformedTextNamesTheParameter) {
  EXPECT_EQ(error_of([] { parsed("10.0.0.300", ""); }),
            "dds.interfaces: '10.0.0.300' is not an IPv4 address (a comma-separated list of this host's "
            "addresses)");
  EXPECT_EQ(error_of([] { parsed("10.0.0.2,", ""); }).rfind("dds.interfaces: '' is not an IPv4 address", 0),
            0u);
  for (const char* bad : {"10.0.0.1", "10.0.0.1:0", "10.0.0.1:70000", "host:11811", "10.0.0.1:11811x"})
    EXPECT_EQ(error_of([&] { parsed("", bad); }).rfind(std::string("dds.discovery_servers: '") + bad, 0), 0u)
        << bad;
  EXPECT_EQ(error_of([] { parsed("", ";;"); }), "dds.discovery_servers: ';;' names no server");
}

TEST(ParticipantNetwork, AllowListRestrictsTheUdpTransportOfALanProfile) {
  const auto qos = qos_of("rehab_lan", parsed("10.0.0.2", ""));
  EXPECT_FALSE(qos.transport().use_builtin_transports) << "no shared memory across hosts";
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  const auto* udp =
      dynamic_cast<const rtps::UDPv4TransportDescriptor*>(qos.transport().user_transports[0].get());
  ASSERT_NE(udp, nullptr);
  EXPECT_EQ(udp->interfaceWhiteList, (std::vector<std::string>{"10.0.0.2"}));
  // The profile's own descriptor is untouched: a second participant without the list has none.
  const auto plain = qos_of("rehab_lan", {});
  EXPECT_TRUE(dynamic_cast<const rtps::UDPv4TransportDescriptor*>(plain.transport().user_transports[0].get())
                  ->interfaceWhiteList.empty());
  EXPECT_EQ(plain.wire_protocol().builtin.discovery_config.discoveryProtocol,
            eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE);
}

TEST(ParticipantNetwork, LocalProfileIsSharedMemoryBesidesLoopbackUdp) {
  const auto qos = qos_of("rehab_local", {});
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  ASSERT_EQ(qos.transport().user_transports.size(), 2u);
  const auto* shm =
      dynamic_cast<const rtps::SharedMemTransportDescriptor*>(qos.transport().user_transports[0].get());
  ASSERT_NE(shm, nullptr) << "shared memory first";
  EXPECT_GE(shm->segment_size(), 64u * 1024u) << "room for the calibration model message";
  const auto* udp =
      dynamic_cast<const rtps::UDPv4TransportDescriptor*>(qos.transport().user_transports[1].get());
  ASSERT_NE(udp, nullptr);
  EXPECT_EQ(udp->interfaceWhiteList, (std::vector<std::string>{"127.0.0.1"}))
      << "nothing leaves the computer";
  // No fixed locators: each transport announces its own, so peers on this computer see an SHM locator.
  EXPECT_TRUE(qos.wire_protocol().default_unicast_locator_list.empty());
  // An allow-list is for hosts: shared memory would bypass it.
  EXPECT_NE(error_of([] { qos_of("rehab_local", parsed("10.0.0.2", "")); }).find("is not UDPv4"),
            std::string::npos);
}

TEST(ParticipantNetwork, DiscoveryServerClientGetsTheServersByPosition) {
  const auto qos = qos_of("rehab_lan_ds", parsed("10.0.0.2", "10.0.0.2:11811;10.0.0.3:11812"));
  const auto& servers = qos.wire_protocol().builtin.discovery_config.m_DiscoveryServers;
  ASSERT_EQ(servers.size(), 2u);
  eprosima::fastrtps::rtps::GuidPrefix_t id1;
  ASSERT_TRUE(rtps::get_server_client_default_guidPrefix(1, id1));
  EXPECT_EQ(servers.back().guidPrefix, id1) << "the position is the server id (fastdds discovery -i 1)";
  EXPECT_EQ(servers.back().metatrafficUnicastLocatorList.begin()->port, 11812u);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  // Only the backup named: it keeps its id.
  const auto backup_only = qos_of("rehab_lan_ds", parsed("", ";10.0.0.3:11812"));
  ASSERT_EQ(backup_only.wire_protocol().builtin.discovery_config.m_DiscoveryServers.size(), 1u);
  EXPECT_EQ(backup_only.wire_protocol().builtin.discovery_config.m_DiscoveryServers.front().guidPrefix, id1);
}

TEST(ParticipantNetwork, SettingsThatDoNotFitTheProfileAreRefused) {
  EXPECT_NE(
      error_of([] { qos_of("rehab_loopback", parsed("10.0.0.2", "")); }).find("fixes its own addresses"),
      std::string::npos);
  EXPECT_NE(error_of([] {
              qos_of("rehab_lan", parsed("", "10.0.0.1:11811"));
            }).find("the profile does not discover through servers; use rehab_lan_ds"),
            std::string::npos);
  EXPECT_NE(error_of([] { qos_of("rehab_lan_ds", {}); }).find("set dds.discovery_servers"),
            std::string::npos);
}

}  // namespace
}  // namespace rehab::components
