# rehab-mapper parameters (docs/COMPONENTS.md). Override with --param NAME=VALUE.
mapper:
  ros__parameters:
    dds:
      domain_id: 0
      participant_profile: rehab_loopback
    lifecycle:
      autostart: true
    diagnostics:
      period_s: 1.0
    model:
      file: ""          # required for now: --model (rehab calibrate -o); the model topic is phase 2
    mode: model         # paper | baseline | model (the model's own params.mode)
