// `rehab discovery-server`: a Fast DDS discovery server for a rig without multicast (docs/DEPLOYMENT.md), the
// server `fastdds discovery -i ID` runs (same GUID prefix per id, so clients find it by position in
// dds.discovery_servers), made from the rehab_discovery_server profile with the host's interface allow-list
// applied as to every component. Why not `fastdds discovery` itself: it cannot take an allow-list, and a
// server without one answers a client on its own host at 127.0.0.1, where a client restricted to the rig's
// interface does not listen: on that host nothing would be discovered.
//
//   rehab discovery-server --id 0 --address 10.0.0.2 --interfaces 10.0.0.2    # until Ctrl-C / SIGTERM
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/utils/IPLocator.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <iostream>
#include <memory>

#include "cmd_rig.hpp"
#include "dds_cli.hpp"
#include "launch_file.hpp"
#include "rehab/core/error.hpp"

namespace rehab::cli {
namespace {

namespace dds = eprosima::fastdds::dds;
namespace rc = rehab::components;

struct ServerOptions {
  DdsOptions dds;
  int id = 0;
  std::string address;
  int port = 11811;
};

void serve(const ServerOptions& o) {
  rc::load_profiles(o.dds.qos_profiles);
  dds::DomainParticipantQos qos = rc::participant_qos(o.dds.participant_profile, o.dds.settings(),
                                                      "rehab/discovery_server_" + std::to_string(o.id));
  auto& builtin = qos.wire_protocol().builtin;
  require(
      builtin.discovery_config.discoveryProtocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::SERVER ||
          builtin.discovery_config.discoveryProtocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::BACKUP,
      "rehab discovery-server: participant profile '" + o.dds.participant_profile +
          "' is not a discovery server's (rehab_discovery_server)");
  if (!eprosima::fastdds::rtps::get_server_client_default_guidPrefix(o.id, qos.wire_protocol().prefix))
    throw InputError("rehab discovery-server: --id " + std::to_string(o.id) + " has no server GUID prefix");
  eprosima::fastrtps::rtps::Locator_t listen;
  if (!eprosima::fastrtps::rtps::IPLocator::setIPv4(listen, o.address))
    throw InputError("rehab discovery-server: --address '" + o.address + "' is not an IPv4 address");
  listen.port = static_cast<std::uint32_t>(o.port);
  if (!local_ipv4_addresses().count(o.address))
    throw InputError("rehab discovery-server: --address " + o.address +
                     " is not an address of this computer (`ip -4 addr` lists them)");
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(listen);

  StopOnSignal stop;
  dds::DomainParticipant* p = dds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<dds::DomainId_t>(o.dds.domain), qos);
  if (p == nullptr)
    throw rc::DdsError("cannot create discovery server " + std::to_string(o.id) + " on " + o.address + ":" +
                       std::to_string(o.port) + " (is the address this host's, the port free?)");
  std::cout << "discovery server " << o.id << " on " << o.address << ":" << o.port
            << rc::describe(o.dds.settings()) << " (GUID prefix " << qos.wire_protocol().prefix
            << "); Ctrl-C stops it\n"
            << std::flush;
  while (!stop.stopped()) sleep_a_bit();
  if (dds::DomainParticipantFactory::get_instance()->delete_participant(p) != ReturnCode_t::RETCODE_OK)
    std::cerr << "rehab discovery-server: warning: deleting the server participant failed\n";
}

}  // namespace

void add_discovery_server_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "discovery-server", "Run a Fast DDS discovery server for the rig's hosts (as fastdds discovery -i ID)");
  auto o = std::make_shared<ServerOptions>();
  o->dds.participant_profile = "rehab_discovery_server";
  o->dds.identity = "discovery_server";  // with --secure: the keys' identity that may read and write nothing
  o->dds.add_to(*cmd);
  cmd->add_option("--id", o->id,
                  "server id: its position in dds.discovery_servers (0 the primary, 1 the backup)")
      ->capture_default_str()
      ->check(CLI::Range(0, 255));
  cmd->add_option("--address", o->address, "IPv4 address to listen on (this host's on the rig network)")
      ->required();
  cmd->add_option("--port", o->port, "UDP port to listen on")
      ->capture_default_str()
      ->check(CLI::Range(1, 65535));
  cmd->callback([o] { with_dds_errors("rehab discovery-server", [&] { serve(*o); }); });
}

}  // namespace rehab::cli
