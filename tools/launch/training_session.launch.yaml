# A training session on one computer: `rehab launch tools/launch/training_session.launch.yaml` from the
# repository root (docs/CLI.md § rehab launch). Make the model first:
#   build/bin/rehab calibrate data/bandai-namco-2 -o out/model.yaml
# Ctrl-C stops all three cleanly; if one dies, the others are stopped and launch exits 1 naming it.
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
