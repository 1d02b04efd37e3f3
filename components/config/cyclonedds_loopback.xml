<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Eclipse Cyclone DDS (0.10, Debian 12 cyclonedds-dev) configuration that discovers the rehab-rig components
  on their Fast DDS participant profile rehab_loopback (qos_profiles.xml): UDPv4 on 127.0.0.1 only, unicast,
  no multicast, SPDP sent to the unicast discovery ports of participant ids 0..31 on 127.0.0.1.
  Used by the interop test (tests/dds/cyclone_interop_test.cpp) and by a ROS 2 node with rmw_cyclonedds_cpp
  on the rig computer (docs/TOPICS.md, "Other DDS vendors and ROS 2"):

    CYCLONEDDS_URI=file://$PWD/components/config/cyclonedds_loopback.xml <program>

  Both vendors derive a participant's unicast discovery port from its index (RTPS 9.6.1.1:
  7400 + 250 * domain + 10 + 2 * index), so each finds the other by probing indices:
    ParticipantIndex auto        Cyclone takes the lowest free index and listens on its port (without an
                                 index it would listen on a random port that Fast DDS never probes);
    MaxAutoParticipantIndex 31   Cyclone probes indices 0..31 on the peers, as Fast DDS does
                                 (maxInitialPeersRange 32), and may itself take any index Fast DDS probes.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
