// The multi-host half of ParticipantSettings (dds.hpp), applied to a participant profile's QoS: the
// interface allow-list on the profile's UDP transports and the discovery servers of a client profile.
//
//   dds::DomainParticipantQos qos;   // from get_participant_qos_from_profile(profile, qos)
//   apply_network_settings(settings, profile, qos);   // in the Participant constructor
//
// Settings that do not fit the profile are an InputError naming the parameter (dds.interfaces,
// dds.discovery_servers) and the profile: an allow-list on a profile with the builtin transports (shared
// memory would bypass it) or fixed addresses (rehab_loopback), servers for a profile that is no discovery
// client, a client profile without servers.
#pragma once

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <string>

#include "rehab/components/dds.hpp"

namespace rehab::components {

void apply_network_settings(const ParticipantSettings& settings, const std::string& profile,
                            eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace rehab::components
