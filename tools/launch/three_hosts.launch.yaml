# A training session across the rig's three computers (docs/DEPLOYMENT.md): run on each computer, from the
# repository root, its share:
#   sensor PC:    build/bin/rehab launch tools/launch/three_hosts.launch.yaml --host sensor
#   control PC:   build/bin/rehab launch tools/launch/three_hosts.launch.yaml --host control
#   actuator PC:  build/bin/rehab launch tools/launch/three_hosts.launch.yaml --host actuator
# and check the whole file anywhere first: rehab launch tools/launch/three_hosts.launch.yaml --check
# Make the model first (on the control PC): build/bin/rehab calibrate data/bandai-namco-2 -o out/model.yaml
domain: 7
discovery:
  mode: multicast          # server: no multicast needed (discovery servers on the hosts marked below)
  port: 11811              # the discovery servers' UDP port (mode server)
hosts:                     # each node gets this host's interface as its DDS allow-list (dds.interfaces)
  sensor:
    address: 10.213.0.1    # its IPv4 address on the rig network (set your own)
  control:
    address: 10.213.0.2
    # discovery_server: 0  # with mode server: this host runs discovery server 0 ...
  actuator:
    address: 10.213.0.3
    # discovery_server: 1  # ... and this one the backup, server 1
nodes:
  - name: mapper
    host: control
    executable: rehab-mapper
    params: components/config/mapper.params.yaml
    args: [--model, out/model.yaml]
  - name: actuator_bridge
    host: actuator
    executable: rehab-actuator-bridge
    params: components/config/actuator_bridge.params.yaml
  - name: sensor_bridge
    host: sensor
    executable: rehab-sensor-bridge
    params: components/config/sensor_bridge.params.yaml
    parameters:
      replay:
        file: data/bandai-namco-2/dataset-2_walk_normal_008.bvh
        loop: true
        min_subscribers: 1   # start when the mapper listens
  - name: console            # the operator's console on the control PC: http://127.0.0.1:8765/ there
    host: control
    executable: rehab-console
    params: components/config/console.params.yaml
    respawn: true            # not in the safety path: its exit stops nothing, it comes back
