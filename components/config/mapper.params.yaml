# rehab-mapper parameters (docs/COMPONENTS.md). Override with --param NAME=VALUE.
mapper:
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
      file: ""          # --model (rehab calibrate -o): loaded on configure; empty: wait for the model topic
      topic: true       # take models from rt/rehab/calibration/model (at a cycle boundary)
    mode: model         # model (the model's own params.mode) or any mode of rehab evaluate --mode
    limits_file: ""     # actuator position limits a model must fit (rehab::leg_range); empty: joint_limits.yaml in
                        # the config dir (beside this file's defaults, REHAB_COMPONENTS_CONFIG_DIR)
