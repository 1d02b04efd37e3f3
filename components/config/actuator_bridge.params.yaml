# rehab-actuator-bridge parameters (docs/COMPONENTS.md). Override with --param NAME=VALUE.
actuator_bridge:
  ros__parameters:
    dds:
      domain_id: 0
      participant_profile: rehab_loopback
    lifecycle:
      autostart: true
    diagnostics:
      period_s: 1.0
    side: right-arm-left-leg      # the driven leg is the other side's
    control:
      rate_hz: 100.0              # control tick: simulation step / drive datagram, and actuator state rate
    setpoint_timeout_s: 0.1       # no setpoint for this long: hold
    backend: sim                  # sim (simulated joints) or udp (a real drive, docs/UDP.md)
    limits:
      hip:
        min_deg: -30.0
        max_deg: 60.0
        max_velocity_deg_s: 400.0
      knee:
        min_deg: -5.0
        max_deg: 80.0
        max_velocity_deg_s: 600.0
    sim:
      natural_frequency_hz: 4.0   # second-order joint: w = 2 pi f
      damping_ratio: 1.0          # critically damped
      substeps: 10                # integration steps per control period
      initial:
        hip_deg: 0.0
        knee_deg: 0.0
    udp:                          # backend udp: one drive-command datagram per control tick
      drive_address: 127.0.0.1    # the drive's IPv4 address
      drive_port: 7312
      initial:                    # where the drive is at start: the first command slews from here
        hip_deg: 0.0
        knee_deg: 0.0
