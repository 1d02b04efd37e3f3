# A training session on one computer: `rehab launch tools/launch/training_session.launch.yaml` from the
# repository root (docs/CLI.md § rehab launch). Make the model first:
#   build/bin/rehab calibrate data/bandai-namco-2 -o out/model.yaml
# Ctrl-C stops them all cleanly; if one of the first three dies, the others are stopped and launch exits 1
# naming it (the console is respawned instead).
domain: 7                                   # --domain for every node (rehab launch --domain wins)
nodes:
  - name: mapper
    executable: rehab-mapper                # in build/bin, next to rehab; or a path
    params: components/config/mapper.params.yaml
    args: [--model, out/model.yaml]
  - name: actuator_bridge
    executable: rehab-actuator-bridge
    params: components/config/actuator_bridge.params.yaml
  - name: sensor_bridge
    executable: rehab-sensor-bridge
    params: components/config/sensor_bridge.params.yaml
    parameters:                             # --param NAME=VALUE each (nested maps: dotted names)
      replay:
        file: data/bandai-namco-2/dataset-2_walk_normal_008.bvh
        speed: 1.0
        loop: true
        min_subscribers: 1                  # start when the mapper listens
  - name: console                           # the operator's console: http://127.0.0.1:8765/ (docs/CONSOLE.md)
    executable: rehab-console
    params: components/config/console.params.yaml
    respawn: true                           # not in the safety path: its exit stops nothing, it comes back
    # parameters: {operator_token: ...}     # control from the page (re-arm, sessions) needs a token
