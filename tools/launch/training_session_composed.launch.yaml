# The training session of training_session.launch.yaml with the safety path in one process: the sensor
# bridge, mapper and actuator bridge composed in one rehab-rig (docs/COMPONENTS.md "Composition"), the
# console in its own process (respawned: never in the safety path). Each composed component keeps its node
# name, params file, parameters, lifecycle and diagnostics: `rehab lifecycle get mapper` works as before.
#   build/bin/rehab calibrate data/bandai-namco-2 -o out/model.yaml
#   build/bin/rehab launch tools/launch/training_session_composed.launch.yaml
domain: 7
nodes:
  - name: rig
    container:                              # one rehab-rig process; the components in start order
      - name: mapper
        params: components/config/mapper.params.yaml
        parameters: {model: {file: out/model.yaml}}
      - name: actuator_bridge
        params: components/config/actuator_bridge.params.yaml
      - name: sensor_bridge
        params: components/config/sensor_bridge.params.yaml
        parameters:
          replay:
            file: data/bandai-namco-2/dataset-2_walk_normal_008.bvh
            speed: 1.0
            loop: true
            min_subscribers: 1              # start when the mapper listens
  - name: console
    executable: rehab-console
    params: components/config/console.params.yaml
    respawn: true
