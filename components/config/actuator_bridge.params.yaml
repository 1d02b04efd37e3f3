# rehab-actuator-bridge parameters (docs/COMPONENTS.md, docs/SAFETY.md). Override with --param NAME=VALUE.
actuator_bridge:
  ros__parameters:
    dds:
      domain_id: 0
      participant_profile: rehab_loopback   # rehab_lan / rehab_lan_ds across hosts (docs/DEPLOYMENT.md)
      interfaces: ""                        # this host's rig-network IPv4 addresses, comma-separated (allow-list)
      discovery_servers: ""                 # rehab_lan_ds: IPv4:port;IPv4:port of discovery servers 0, 1, ...
      secure_dir: ""                        # DDS-Security keys (rehab keys init, docs/DEPLOYMENT.md); --secure DIR; empty: plain
      identity: ""                          # the identity of secure_dir to run as; empty: the node's own name
    lifecycle:
      autostart: true
    diagnostics:
      period_s: 1.0
    side: right-arm-left-leg      # the driven leg is the other side's
    control:
      rate_hz: 100.0              # control tick: envelope step, simulation step / drive datagram, state rate
      setpoint_delay_s: 0.02      # setpoints played by their stamps this far behind the fastest transit,
                                  # interpolated to the tick: arrival jitter up to delay minus one setpoint
                                  # period never becomes a step (docs/SAFETY.md). 0: the latest arrived, held
      setpoint_interpolation: linear  # linear: through every setpoint (control rate = setpoint rate); cubic:
                                  # the B-spline, for a control rate above the setpoint rate (1 kHz control,
                                  # 100 Hz setpoints: delay two setpoint periods + jitter, 0.03)
    limits_file: ""               # the motion envelope (empty: components/config/joint_limits.yaml)
    protective_stop:
      setpoint_deadline_s: 0.03   # no setpoint message for this long (steady clock): latched stop
      max_limited_in_row: 50      # control periods in a row the envelope had to change while tracking: latched
                                  # stop (50 is 0.5 s at 100 Hz: set 500 at 1 kHz for the same time)
      following_error: true       # measured vs commanded beyond interaction_limits (limits_file) for too long
      interaction_torque: false   # |measured torque| beyond interaction_limits, on backends that measure it.
                                  # Off: the simulated joints' torque is the whole drive torque (I a, up to
                                  # 209 N m hip / 105 N m knee at the envelope's acceleration limits), not the
                                  # interaction with the patient; docs/SAFETY.md
    soft_start:
      ramp_in_s: 2.0              # the target blends from the posture to the live setpoint over this time
    backend: sim                  # sim (simulated joints), udp (a real drive, docs/UDP.md) or cia402 (CiA 402
                                  # drives over CANopen, docs/DRIVES.md)
    sim:
      natural_frequency_hz: 4.0   # error dynamics of the simulated position drive: w = 2 pi f
      damping_ratio: 1.0          # critically damped
      substeps: 10                # integration steps per control period
      inertia:                    # the joints' inertia: the measured torque is I times the drive's acceleration
        hip_kg_m2: 1.5
        knee_kg_m2: 0.4
      initial:                    # the simulated joints' posture at start
        hip_deg: 0.0
        knee_deg: 0.0
    udp:                          # backend udp: one drive-command datagram per control tick
      drive_address: 127.0.0.1    # the drive's IPv4 address: commands go to it, drive states are taken from it only
      drive_port: 7312
      feedback_address: 127.0.0.1 # bind address for the drive's drive-state datagrams (0.0.0.0: any interface)
      feedback_port: 7313         # their port; the joint state is the drive's measured one. 0: no feedback,
                                  # the state is the command (a WARN on diagnostics): only for a drive that
                                  # cannot report
      feedback_timeout_s: 0.05    # no drive state for this long (steady clock): drive fault, latched stop
      feedback_wait_s: 1.0        # activation waits this long for a fresh drive state, else it fails
      initial:                    # the commanded posture until the first command; without feedback also
        hip_deg: 0.0              # where the soft start begins (set it to where the drive is)
        knee_deg: 0.0
    can:                          # backend cia402: the CAN bus
      interface: cannelloni:20000:127.0.0.1:20001  # socketcan:can0 | cannelloni:LOCALPORT:HOST:REMOTEPORT
      trace: ""                   # every frame to FILE: *.pcap (Wireshark) or *.log (candump); empty: none
    cia402:                       # backend cia402 (docs/DRIVES.md)
      drives_file: ""             # node ids, units, objects (empty: drives.yaml beside limits_file)
      boot_timeout_s: 2.0         # per drive: boot-up after NMT reset communication, first TPDOs after start
      sdo_timeout_s: 0.5
      master_heartbeat_s: 0.05    # the bridge's heartbeat (0x700 + 127)
      drive_consumer_ms: 150      # each drive's 0x1016 for the bridge: silent this long -> 0x6007 reaction
      drive_heartbeat_ms: 10      # each drive's 0x1017
      drive_heartbeat_timeout_s: 0.03  # a drive silent this long: drive_fault (3 control periods)
      enable_timeout_s: 1.0       # activation: both drives in Operation enabled within this, else it fails
      tpdo_timeout_periods: 0     # a drive with no TPDO1 for this many periods: drive_fault (0: off, the
                                  # heartbeat alone; 2 stops within 3 periods at any rate, docs/DRIVES.md)
      sync_priority: 40           # the SYNC thread's SCHED_FIFO priority, 1..99 (0: normal scheduling); not
                                  # permitted (no CAP_SYS_NICE / RLIMIT_RTPRIO): logged, normal scheduling
