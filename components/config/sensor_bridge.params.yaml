# rehab-sensor-bridge parameters (docs/COMPONENTS.md). Override with --param NAME=VALUE.
sensor_bridge:
  ros__parameters:
    dds:
      domain_id: 0
      participant_profile: rehab_loopback   # rehab_lan / rehab_lan_ds across hosts (docs/DEPLOYMENT.md)
      interfaces: ""                        # this host's rig-network IPv4 addresses, comma-separated (allow-list)
      discovery_servers: ""                 # rehab_lan_ds: IPv4:port;IPv4:port of discovery servers 0, 1, ...
      secure_dir: ""                        # DDS-Security keys (rehab keys init, docs/DEPLOYMENT.md); --secure DIR
      identity: ""                          # the identity of secure_dir to run as; empty: the node's own name
    lifecycle:
      autostart: true                       # false: wait for configure/activate on the command topic
    diagnostics:
      period_s: 1.0
    source:
      kind: file                            # file (replay.*), udp (live datagrams, docs/UDP.md), imu (IMU
                                            # topics, imu.*) or mvn (Xsens MVN, mvn.*, docs/IMU.md) (--source)
    replay:
      file: ""                              # required: --file; .c3d .bvh .amc .csv (docs/FORMATS.md)
      speed: 1.0                            # times real time (--speed)
      loop: false                           # start over at the end (--loop)
      publish_leg: false                    # also rt/rehab/leg/joint_states (calibration sessions; also udp)
      publish_healthy: false                # also rt/rehab/healthy/joint_states: the other arm and healthy leg (self
                                            # sessions; file only: the UDP datagram has no healthy pair)
      side: right-arm-left-leg              # which arm and leg; names the joints (also udp)
      rate_hz: 100.0                        # resample on load; 0 keeps the file's rate
      min_subscribers: 0                    # on activation, wait for this many arm subscribers ...
      min_leg_subscribers: -1               # ... and leg subscribers (publish_leg); -1: as min_subscribers
      min_healthy_subscribers: -1           # ... and healthy-pair subscribers (publish_healthy); -1: as min_subscribers
      wait_timeout_s: 10.0                  # ... at most this long (0: forever), then start anyway (WARN)
      exit_when_done: false                 # shut down (exit 0) once the trial is replayed and acknowledged
    udp:                                    # source.kind udp
      bind_address: 127.0.0.1               # 0.0.0.0: every interface (the mocap computer on the LAN)
      port: 7311                            # 0: any free port (shown as udp_port on diagnostics)
      receive_buffer_bytes: 1048576         # SO_RCVBUF asked for (the kernel may cap it: WARN, see UDP.md)
      max_queued_datagrams: 1000            # received, not yet handled; more are dropped (counted)
    imu:                                    # source.kind imu (docs/IMU.md)
      calibration: ""                       # required: the file of rehab imu calibrate (same replay.side)
      max_calibration_age_h: 12.0           # refused when recorded longer ago than this (0: no limit)
      sync_tolerance_s: 0.004               # a sample set's stamps may spread this much (half a period at 100 Hz)
      max_lag_s: 0.1                        # a segment this far behind the newest stamp: its set is dropped
      max_pending_samples: 1000             # samples waiting on a silent segment; more: the oldest set is dropped
      reliable: false                       # false: best-effort readers (a ROS 2 driver's SensorDataQoS);
                                            # true: reliable (rehab play of a bag: nothing lost)
      topics:                               # ROS topic per segment; "": /rehab/imu/<side_>segment/data_raw
        thorax: ""                          #   (/rehab/imu/thorax/data_raw, /rehab/imu/right_forearm/data_raw ...,
        upper_arm: ""                       #   as rehab imu synth writes); e.g. /imu/thorax for a driver
        forearm: ""
        pelvis: ""                          # the leg's three with replay.publish_leg (calibration sessions)
        thigh: ""
        shank: ""
    mvn:                                    # source.kind mvn: the Xsens MVN Network Streamer (docs/IMU.md)
      bind_address: 127.0.0.1               # 0.0.0.0: every interface (the MVN computer on the LAN)
      port: 9763                            # MVN's default streaming port; 0: any free port (mvn_port on diagnostics)
      receive_buffer_bytes: 1048576         # SO_RCVBUF asked for
      angles: segments                      # segments: type 02 quaternions, the rig's angle definitions;
                                            # joints: type 20, MVN's own joint angles (shoulder from its clavicle)
      character: 0                          # the avatar (character id) to follow
    validate:                               # plausible ranges (deg); a value outside travels as NaN, counted
      shoulder: {min_deg: -180.0, max_deg: 180.0}
      elbow: {min_deg: -90.0, max_deg: 180.0}
      hip: {min_deg: -90.0, max_deg: 150.0}
      knee: {min_deg: -90.0, max_deg: 180.0}
      max_seq_gap: 1000                     # a larger seq jump is a source restart, not lost samples
      resync_after: 50                      # this many ordering/time refusals in a row: restart, resync
