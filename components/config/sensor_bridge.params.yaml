# rehab-sensor-bridge parameters (docs/COMPONENTS.md). Override with --param NAME=VALUE.
sensor_bridge:
  ros__parameters:
    dds:
      domain_id: 0
      participant_profile: rehab_loopback   # rehab_lan when components run on several computers
    lifecycle:
      autostart: true                       # false: wait for configure/activate on the command topic
    diagnostics:
      period_s: 1.0
    replay:
      file: ""                              # required: --file; .c3d .bvh .amc .csv (docs/FORMATS.md)
      speed: 1.0                            # times real time (--speed)
      loop: false                           # start over at the end (--loop)
      publish_leg: false                    # also rt/rehab/leg/joint_states (calibration sessions)
      side: right-arm-left-leg
      rate_hz: 100.0                        # resample on load; 0 keeps the file's rate
      min_subscribers: 0                    # on activation, wait for this many arm subscribers ...
      wait_timeout_s: 10.0                  # ... at most this long (0: forever), then start anyway (WARN)
