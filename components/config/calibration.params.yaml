# rehab-calibration parameters (docs/COMPONENTS.md). Override with --param NAME=VALUE.
calibration:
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
    model:
      file: ""                  # required: --model; the model file written at the end of each session
    side: right-arm-left-leg    # as the sensor bridge's replay.side
    session:
      rate_hz: 100.0            # the sensor bridge's replay.rate_hz: the streams' sample rate
      start_on_activate: false  # true: activation starts a session (no SESSION_START needed)
      max_samples: 1000000      # per stream and session; more fails the session
      kind: population          # population: arm + leg streams (calibrate); self: the patient's healthy pair
                                # (rt/rehab/healthy/joint_states, calibrate_mirrored; docs/COMPONENTS.md)
    self:                       # session.kind self
      min_cycles: 20            # fewer cycles used fails the session (ERROR on diagnostics, no model)
      prior_file: ""            # a population model for `side`: fit the blend (calibrate_blended); empty: self alone
