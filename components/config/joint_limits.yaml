# The motion envelope of the driven leg's joints (docs/SAFETY.md): the one place for the joint limits.
# rehab-actuator-bridge sends every command through the limiter built from it (no command reaches a backend
# any other way); rehab-mapper refuses a model whose leg curves can leave the position limits.
# Degrees and seconds. Every field is required.
#
#   min/max_position_deg     hard limits: the joint never leaves them, whatever the setpoints do
#   soft_margin_deg          setpoints are clamped this far inside the hard limits (the soft limits)
#   max_velocity_deg_s, max_acceleration_deg_s2, max_jerk_deg_s3
#                            symmetric limits of the commanded motion
#
# Velocities, accelerations and jerks of healthy walking at 100 Hz (the bundled leg curves, docs/SAFETY.md)
# pass unchanged; a step or a stream alternating between the limits becomes limited motion.
joint_limits:
  hip:
    min_position_deg: -30.0
    max_position_deg: 60.0
    soft_margin_deg: 2.0
    max_velocity_deg_s: 400.0
    max_acceleration_deg_s2: 6000.0
    max_jerk_deg_s3: 400000.0
  knee:
    # The bundled walking reaches 83.4 deg (bandai walk_active_002) and -11.8 deg (data/ as a whole): a model
    # of it is refused below that (docs/SAFETY.md, model plausibility). Confirm against the real actuator.
    min_position_deg: -15.0
    max_position_deg: 90.0
    soft_margin_deg: 2.0
    max_velocity_deg_s: 600.0
    max_acceleration_deg_s2: 10000.0
    max_jerk_deg_s3: 600000.0
