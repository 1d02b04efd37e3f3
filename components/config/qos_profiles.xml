<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The one Fast DDS (2.9) XML profiles file of the rehab-rig components (docs/COMPONENTS.md, docs/TOPICS.md).
  Every component loads it once at start-up (option qos_profiles / -q); participants, writers and readers are
  created from the profiles below by name, never from QoS written in code.

  Participants (parameter dds.participant_profile):
    rehab_loopback  UDPv4 restricted to 127.0.0.1, unicast only (no multicast group): all components on one
                    computer, nothing leaves it (the tests use it).
    rehab_local     as rehab_loopback, plus Fast DDS's shared-memory transport between this computer's
                    participants (UDP on 127.0.0.1 stays for discovery and for peers without it): the faster
                    hop on one computer (docs/BENCHMARKS.md "Hop cost"). Not with an interface allow-list.
    rehab_lan       across hosts, simple discovery by multicast (239.255.0.1) and unicast user data: UDPv4
                    only. No shared memory: Fast DDS's SHM transport (on in the builtin transports) goes
                    through /dev/shm, which containers and network namespaces on one machine may share, so it
                    would bypass the network (and an interface allow-list) between them.
    rehab_lan_ds    across hosts without multicast: a client of Fast DDS discovery servers (`fastdds discovery`,
                    fastdds-tools), UDPv4 only as rehab_lan. Every client names the servers, a primary and a
                    backup, and is discovered through both: either one may stop or restart.
    rehab_discovery_server  the transport of such a server (`fastdds discovery -i ID -l ADDRESS -p PORT
                    -x rehab_discovery_server@THIS_FILE`): UDPv4 only.
  Addresses are deployment settings, not profile contents (this XML has no variable substitution): the
  interface allow-list (parameter dds.interfaces) and the discovery servers' locators (dds.discovery_servers)
  come from each component's params or `rehab launch` hosts and are applied to the profile in code
  (components/runtime/src/participant_network.cpp); the profile chooses the discovery mode.
  DDS-Security (parameter dds.secure_dir, --secure DIR) is not a profile: the same participant profiles get
  the builtin security plugins' properties, with the key directory's files, in code
  (components/runtime/src/participant_security.cpp, docs/DEPLOYMENT.md "Secure rig"); no QoS changes.
  Writers / readers, by topic role:
    rehab_stream_*    sample streams (arm/leg samples, leg setpoints, actuator state): reliable, keep last
                      200 (2 s at 100 Hz) so a reader that keeps up loses nothing. The writer is transient
                      local, its readers volatile (a late reader gets nothing old) except the recorder's
                      (rehab_recorder_reader, transient local: it loses nothing from the first sample on). The 200
                      samples of a history are allocated when the endpoint is created (allocated_samples;
                      Fast DDS's default is 100, the rest on demand), their payloads at the type's size and
                      grown in place for a larger sample (PREALLOCATED_WITH_REALLOC): the resident set does
                      not step up the first time a scheduling stall fills a history (docs/BENCHMARKS.md
                      "Memory").
    rehab_setpoint_*  the leg setpoints (mapper -> actuator bridge): the stream profile plus a DDS deadline of
                      100 ms (10 periods at 100 Hz) and an automatic liveliness lease of 500 ms; the actuator
                      bridge latches a protective stop when either is missed (docs/SAFETY.md). They are the
                      wire contract and a backstop: a writer offering a longer deadline does not match at
                      all; the bridge's own steady-clock deadline (30 ms, its parameter) acts first. A reader
                      without a deadline (recorder, topic echo) matches: it requests none.
    rehab_latched_*   the last value is what matters (restored cycle; the calibration model): reliable,
                      transient local, keep last 1: a late reader gets the current one.
    rehab_command_*   lifecycle commands: reliable, volatile (an old command is never replayed), keep last 20.
    rehab_diag_*      diagnostics at 1 Hz: reliable, volatile, keep last 10 (ROS 2 /diagnostics default).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rehab_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Initial peers are probed on the ports of participant ids 0..31 of the domain (default 4). -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <!-- One computer's components, rehab_local: Fast DDS's shared-memory transport (segments in /dev/shm).
             A message sent takes one of the sender's buffers until every receiving process has read it;
             with none left, Fast DDS 2.9 takes back the oldest still queued and their messages are lost,
             silently and, as seen, never repaired (tools/bench/findings.md "The shared-memory stall").
             4,096 buffers and queue places per participant (the default is 512) hold seconds of every
             stream of the rig at x4 for a receiver that lags; 2 MiB holds them (messages of a few hundred
             bytes; the calibration model, a few tens of kB, is the largest). -->
        <transport_id>rehab_shm</transport_id>
        <type>SHM</type>
        <segment_size>2097152</segment_size>
        <port_queue_capacity>4096</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <!-- Across hosts: UDPv4 on every interface unless dds.interfaces allows fewer. -->
        <transport_id>rehab_udp_lan</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="rehab_loopback">
      <rtps>
        <!-- Unicast on 127.0.0.1 only: no multicast group is joined, discovery goes to the initial peers. -->
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <userTransports>
          <transport_id>rehab_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="rehab_local">
      <rtps>
        <!-- As rehab_loopback, plus shared memory: participants on this computer exchange data through
             /dev/shm segments (Fast DDS picks SHM for a peer on the same host), UDP on 127.0.0.1 stays for
             discovery's initial peers and for any participant without SHM (another vendor, a tool run with
             rehab_loopback). No locator lists here: each transport announces its own (an SHM locator besides
             the UDP one). -->
        <builtin>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>rehab_shm</transport_id>
          <transport_id>rehab_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="rehab_lan">
      <rtps>
        <userTransports>
          <transport_id>rehab_udp_lan</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="rehab_lan_ds">
      <rtps>
        <builtin>
          <discovery_config>
            <!-- The servers' locators come from dds.discovery_servers (participant_network.cpp). -->
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <!-- How often a client pings a server it has not matched yet (a server restarted, a backup that
                 came up late): 0.5 s, so a restarted server knows every client within a second. -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>500000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>rehab_udp_lan</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="rehab_discovery_server">
      <rtps>
        <builtin>
          <!-- The tool takes the protocol from the profile: without this it would run a plain participant. -->
          <discovery_config><discoveryProtocol>SERVER</discoveryProtocol></discovery_config>
        </builtin>
        <userTransports>
          <transport_id>rehab_udp_lan</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <data_writer profile_name="rehab_stream_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
        <resourceLimitsQos><allocated_samples>200</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Transient local for the recorder (rehab_recorder_reader) only: the history the writer keeps
             anyway for reliability is offered to a transient-local reader, which gets what it missed while
             discovery matched it one way only. The rig's own readers stay volatile and get nothing old. -->
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <!-- Heartbeat every 100 ms, not Fast DDS's 3 s: a lost sample is repaired within a cycle's tenth, and a
           writer waiting for acknowledgments (end of a replay, a command) has them within 0.1 s. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
        <!-- A sample just sent is not resent on a NACK for 50 ms (Fast DDS's default is 0). With 0, the
             writer's nack-suppression timer fires at once after every sample, waking Fast DDS's event thread
             once per sample and per reader: the largest per-sample cost of a writer on this machine kind
             (docs/BENCHMARKS.md "Components"). With 50 ms it is armed once per 50 ms. A lost sample is still
             repaired, at the first heartbeat (100 ms) after those 50 ms: within 150 ms instead of 100. -->
        <nackSupressionDuration><sec>0</sec><nanosec>50000000</nanosec></nackSupressionDuration>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="rehab_stream_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
        <resourceLimitsQos><allocated_samples>200</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Wearable IMUs (sensor_msgs/msg/Imu, the sensor bridge's source.kind imu, rehab play of IMU bags).
         The bridge's reader (rehab_imu_reader) is best effort and volatile, as a ROS 2 IMU driver's
         SensorDataQoS, so that such a driver's writer matches it (a best-effort reader matches any writer);
         a lost sample is not repaired: the bridge drops that instant's set, counted (docs/IMU.md).
         rehab play's writer is reliable (it matches best-effort and reliable readers alike), so that a bag
         played into a bridge with imu.reliable (rehab_imu_reliable_reader) loses nothing. -->
    <data_writer profile_name="rehab_imu_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos>
        <resourceLimitsQos><allocated_samples>100</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="rehab_imu_reliable_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos>
        <resourceLimitsQos><allocated_samples>100</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <data_reader profile_name="rehab_imu_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="rehab_setpoint_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
        <resourceLimitsQos><allocated_samples>200</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Transient local as rehab_stream_writer: for the recorder only. -->
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>100000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
        <!-- A sample just sent is not resent on a NACK for 50 ms (Fast DDS's default is 0). With 0, the
             writer's nack-suppression timer fires at once after every sample, waking Fast DDS's event thread
             once per sample and per reader: the largest per-sample cost of a writer on this machine kind
             (docs/BENCHMARKS.md "Components"). With 50 ms it is armed once per 50 ms. A lost sample is still
             repaired, at the first heartbeat (100 ms) after those 50 ms: within 150 ms instead of 100. -->
        <nackSupressionDuration><sec>0</sec><nanosec>50000000</nanosec></nackSupressionDuration>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="rehab_setpoint_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
        <resourceLimitsQos><allocated_samples>200</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- The recorder's reader of the sample streams and the setpoints (rehab record, docs/RELIABILITY.md
         "The recorder loses nothing"): transient local, so that the writer repairs every sample it sent
         before this reader had matched it back (discovery is not symmetric: a writer that waits for its
         subscribers may start while the recorder does not know it yet, and a volatile reader drops those
         samples for good). A writer's history is 200 samples (0.5 s at a x4 replay): a recorder started
         later than that into a session starts at the oldest one kept. No deadline or liveliness: it
         requests none, so it matches the setpoint writer without watching it. -->
    <data_reader profile_name="rehab_recorder_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
        <resourceLimitsQos><allocated_samples>200</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- The recorder's reader of rt/diagnostics (rehab record): every node writes there, 1-10 times a second,
         into one instance, so the diagnostics reader's 10 samples are a fraction of a second of them and a
         recorder held up that long under load lost one (seen: 1 of 102 with five nodes at 10 Hz). 200 are
         seconds of them. Volatile, as the diagnostics writers are (a transient local reader would not match
         them). -->
    <data_reader profile_name="rehab_recorder_diag_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="rehab_latched_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="rehab_latched_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <data_writer profile_name="rehab_command_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>20</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <!-- Heartbeat every 100 ms, not Fast DDS's 3 s: a lost sample is repaired within a cycle's tenth, and a
           writer waiting for acknowledgments (end of a replay, a command) has them within 0.1 s. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="rehab_command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>20</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <data_writer profile_name="rehab_diag_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="rehab_diag_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
