# The DDS component set (docs/COMPONENTS.md): each component its own process, build/bin/rehab-<name>.
find_package(fastrtps 2.9 REQUIRED)

# The params-file parser on its own (no DDS): the runtime links it, and so does its fuzz target (tests/fuzz).
# With it, the checked YAML field reads of the rig's own files (the launch file, the clinic file).
add_library(rehab_params STATIC runtime/src/params.cpp runtime/src/yaml_fields.cpp)
target_include_directories(rehab_params PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include)
target_link_libraries(rehab_params PUBLIC rehab::core yaml-cpp PRIVATE rehab_warnings)

# Shared runtime: XML profiles, params, lifecycle, diagnostics, signals.
add_library(rehab_components_runtime STATIC
  runtime/src/lifecycle.cpp
  runtime/src/messages.cpp
  runtime/src/dds.cpp
  runtime/src/participant_network.cpp
  runtime/src/node.cpp
  runtime/src/participant_security.cpp
)
add_library(rehab::components_runtime ALIAS rehab_components_runtime)
target_include_directories(rehab_components_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include
                           PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_compile_definitions(rehab_components_runtime
                           PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
target_link_libraries(rehab_components_runtime PUBLIC rehab_params rehab::msgs rehab::core fastrtps
                                               PRIVATE yaml-cpp CLI11::CLI11 rehab_cli_usage rehab_warnings)

# The UDP datagram format (docs/UDP.md): pure encode/decode, unit-tested; and the socket that carries it.
add_library(rehab_udp_datagram STATIC udp/src/udp_datagram.cpp)
target_include_directories(rehab_udp_datagram PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/udp/include)
target_link_libraries(rehab_udp_datagram PRIVATE rehab_warnings)
add_library(rehab_udp_socket STATIC udp/src/udp_socket.cpp)
target_include_directories(rehab_udp_socket PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/udp/include)
target_link_libraries(rehab_udp_socket PUBLIC rehab::core PRIVATE rehab_warnings)

# The motion envelope and the joint limits file (docs/SAFETY.md): pure, unit-tested, no DDS.
add_library(rehab_safety STATIC safety/src/joint_limits.cpp safety/src/motion_envelope.cpp
                               safety/src/safety_supervisor.cpp safety/src/interaction_monitors.cpp
                               safety/src/setpoint_playout.cpp)
add_library(rehab::safety ALIAS rehab_safety)
target_include_directories(rehab_safety PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/safety/include)
target_link_libraries(rehab_safety PUBLIC rehab::core PRIVATE yaml-cpp rehab_warnings)

# The CiA 402 drive profile, pure (docs/DRIVES.md): components/cia402/.
add_subdirectory(cia402)

# DDS-Security keys (docs/DEPLOYMENT.md "Secure rig"): the access table, the governance and permissions it
# generates, the CAs and identities (`rehab keys`), with OpenSSL's C API. No DDS: unit-tested on its own.
find_package(OpenSSL 3 REQUIRED)
add_library(rehab_security STATIC security/src/access_table.cpp security/src/keys.cpp)
add_library(rehab::security ALIAS rehab_security)
target_include_directories(rehab_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/security/include)
target_link_libraries(rehab_security PUBLIC rehab_params rehab::core PRIVATE OpenSSL::Crypto rehab_warnings)

# The backends of the actuator bridge (simulated joints, UDP drive) behind one seam: pure, unit-tested.
add_library(rehab_actuator_sim STATIC actuator_bridge/actuator_sim.cpp actuator_bridge/udp_drive.cpp)
target_include_directories(rehab_actuator_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/actuator_bridge)
target_link_libraries(rehab_actuator_sim PUBLIC rehab_udp_datagram rehab::safety PRIVATE rehab_warnings)

# The reference UDP drive (docs/UDP.md): its pure core, unit-tested, and rehab-drive-sim, a plain program
# (no DDS: it stands for a drive on the rig's network).
add_library(rehab_drive_sim STATIC drive_sim/drive_sim.cpp)
# The reference CiA 402 leg (docs/DRIVES.md): the leg plant and the drives' CSP on it, pure, unit-tested.
add_library(rehab_leg_plant STATIC drive_sim/leg_plant.cpp drive_sim/cia402_reference_leg.cpp)
target_include_directories(rehab_leg_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/drive_sim)
target_link_libraries(rehab_leg_plant PUBLIC rehab::cia402 rehab::safety PRIVATE rehab_warnings)
# The reference CiA 402 leg on a CAN bus (CANopen slaves per joint) and the bridge's cia402 backend (the
# CANopen master and the CiA 402 master profile): both pure over a CanTransport, unit-tested together.
add_library(rehab_cia402_can_leg STATIC drive_sim/cia402_can_leg.cpp drive_sim/cia402_sim.cpp)
target_link_libraries(rehab_cia402_can_leg PUBLIC rehab_leg_plant rehab_canopen PRIVATE rehab_warnings)
add_library(rehab_cia402_drive STATIC actuator_bridge/cia402_drive.cpp)
target_include_directories(rehab_cia402_drive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/actuator_bridge)
target_link_libraries(rehab_cia402_drive PUBLIC rehab::cia402 rehab_canopen rehab::safety PRIVATE rehab_warnings)
target_include_directories(rehab_drive_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/drive_sim)
target_link_libraries(rehab_drive_sim PUBLIC rehab_actuator_sim rehab_udp_datagram PRIVATE rehab_warnings)
add_executable(rehab-drive-sim drive_sim/main.cpp)
target_link_libraries(rehab-drive-sim PRIVATE rehab_drive_sim rehab_cia402_can_leg rehab_udp_socket rehab::safety CLI11::CLI11
                                              rehab_warnings)
target_compile_definitions(rehab-drive-sim PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")

# The sensor bridge's sample validator (both sources): pure, unit-tested.
add_library(rehab_sample_validator STATIC sensor_bridge/sample_validator.cpp)
target_include_directories(rehab_sample_validator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sensor_bridge)
target_link_libraries(rehab_sample_validator PUBLIC rehab_udp_datagram rehab::components_runtime rehab::core
                      PRIVATE rehab_warnings)

# The IMU calibration file's reader (rehab imu angles and the sensor bridge's imu source): one reader.
add_library(rehab_imu_calibration_file STATIC sensor_bridge/imu_calibration_file.cpp)
target_include_directories(rehab_imu_calibration_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sensor_bridge)
target_link_libraries(rehab_imu_calibration_file PUBLIC rehab::core rehab::imu_arm PRIVATE yaml-cpp rehab_warnings)

# The imu and mvn sources' pure parts: time alignment of the segments, their parameters, MVN angles.
add_library(rehab_imu_source STATIC sensor_bridge/imu_time_aligner.cpp sensor_bridge/imu_source_params.cpp
                                    sensor_bridge/mvn_angles.cpp)
target_include_directories(rehab_imu_source PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sensor_bridge)
target_link_libraries(rehab_imu_source PUBLIC rehab::components_runtime rehab::imu_arm rehab::mvn rehab::core
                      PRIVATE rehab_warnings)

# Each component is a library (rehab_<name>_component: the class and its ComponentEntry, <name>_component.hpp)
# and a thin program over it (rehab-<name>, main.cpp); rehab-rig (rig/) runs any set of them in one process.
function(rehab_add_component name folder)
  string(REPLACE "-" "_" lib ${name})
  add_library(rehab_${lib}_component STATIC ${folder}/${lib}_component.cpp)
  target_include_directories(rehab_${lib}_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${folder})
  target_link_libraries(rehab_${lib}_component PUBLIC rehab::components_runtime PRIVATE rehab_warnings)
  add_executable(rehab-${name} ${folder}/main.cpp)
  target_link_libraries(rehab-${name} PRIVATE rehab_${lib}_component rehab_warnings)
endfunction()

add_subdirectory(bag)
add_subdirectory(mvn)

rehab_add_component(sensor-bridge sensor_bridge)
target_sources(rehab_sensor_bridge_component PRIVATE sensor_bridge/file_source.cpp sensor_bridge/udp_source.cpp
                                                     sensor_bridge/imu_source.cpp sensor_bridge/mvn_source.cpp)
target_link_libraries(rehab_sensor_bridge_component PRIVATE rehab::io rehab_sample_validator rehab_udp_socket
                                                            rehab_imu_source rehab_imu_calibration_file)
rehab_add_component(mapper mapper)
target_link_libraries(rehab_mapper_component PRIVATE rehab::io rehab::safety)
target_compile_definitions(rehab_mapper_component PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
rehab_add_component(calibration calibration)
target_link_libraries(rehab_calibration_component PRIVATE rehab::calibration rehab::io)
target_include_directories(rehab_calibration_component PRIVATE ${PROJECT_BINARY_DIR}/generated)
rehab_add_component(actuator-bridge actuator_bridge)
target_link_libraries(rehab_actuator_bridge_component PRIVATE rehab_actuator_sim rehab_udp_socket rehab_cia402_drive)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_safety_tests unit
    SOURCES safety/test/joint_limits_test.cpp safety/test/motion_envelope_test.cpp
            safety/test/safety_supervisor_test.cpp safety/test/interaction_monitors_test.cpp
            safety/test/setpoint_playout_test.cpp
    LIBS rehab::safety)
  target_compile_definitions(rehab_safety_tests
                             PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  rehab_add_test(rehab_security_keys_tests security SOURCES security/test/keys_test.cpp
                 runtime/test/participant_security_test.cpp
    LIBS rehab::security rehab::components_runtime OpenSSL::Crypto)
  # The rig's limits against the bundled walks as the mapper plays them (calibrates: integration).
  rehab_add_test(rehab_played_curves_tests integration SOURCES safety/test/played_curves_test.cpp
    LIBS rehab::safety rehab::calibration rehab::io)
  target_compile_definitions(rehab_played_curves_tests
                             PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  rehab_add_test(rehab_leg_plant_tests unit
    SOURCES drive_sim/leg_plant_test.cpp drive_sim/cia402_reference_leg_test.cpp
    LIBS rehab_leg_plant)
  target_compile_definitions(rehab_leg_plant_tests
                             PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  rehab_add_test(rehab_cia402_drive_tests unit SOURCES actuator_bridge/cia402_drive_test.cpp drive_sim/cia402_sim_test.cpp
    LIBS rehab_cia402_drive rehab_cia402_can_leg)
  target_compile_definitions(rehab_cia402_drive_tests
                             PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  # Its own binary: it replaces the global operator new to count allocations.
  rehab_add_test(rehab_cia402_drive_alloc_tests unit SOURCES actuator_bridge/cia402_drive_alloc_test.cpp
    LIBS rehab_cia402_drive rehab_cia402_can_leg)
  target_compile_definitions(rehab_cia402_drive_alloc_tests
                             PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  rehab_add_test(rehab_cia402_drive_fault_tests fault SOURCES actuator_bridge/cia402_drive_fault_test.cpp
    LIBS rehab_cia402_drive rehab_cia402_can_leg)
  target_compile_definitions(rehab_cia402_drive_fault_tests
                             PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  rehab_add_test(rehab_components_tests unit
    SOURCES runtime/test/lifecycle_test.cpp runtime/test/params_test.cpp runtime/test/messages_test.cpp
            runtime/test/participant_network_test.cpp runtime/test/node_test.cpp
            actuator_bridge/actuator_sim_test.cpp actuator_bridge/udp_drive_test.cpp drive_sim/drive_sim_test.cpp
            udp/test/udp_datagram_test.cpp udp/test/udp_socket_test.cpp sensor_bridge/sample_validator_test.cpp
    LIBS rehab::components_runtime rehab_actuator_sim rehab_drive_sim rehab_sample_validator rehab_udp_socket)
  rehab_add_test(rehab_imu_source_tests unit SOURCES sensor_bridge/imu_source_test.cpp LIBS rehab_imu_source)
  target_compile_definitions(rehab_components_tests
                             PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
endif()

# The operator console (docs/CONSOLE.md): its wire formats, pure and unit-tested; its web server (websocketpp
# with standalone asio, libwebsocketpp-dev + libasio-dev); the component rehab-console.
add_subdirectory(console)

# rehab-rig (docs/COMPONENTS.md "Composition"): any set of the components above in one process; the plan of
# its command line is pure (rig_plan.cpp) and unit-tested.
add_library(rehab_rig_plan STATIC rig/rig_plan.cpp rig/node_set.cpp)
target_include_directories(rehab_rig_plan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/rig)
target_link_libraries(rehab_rig_plan PUBLIC rehab::components_runtime PRIVATE rehab_warnings)
add_executable(rehab-rig rig/rig_main.cpp)
target_link_libraries(rehab-rig PRIVATE rehab_rig_plan rehab_sensor_bridge_component rehab_mapper_component
                                        rehab_actuator_bridge_component rehab_calibration_component
                                        rehab_console_component CLI11::CLI11 rehab_cli_usage rehab_warnings)
target_compile_definitions(rehab-rig PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
target_include_directories(rehab-rig PRIVATE ${PROJECT_BINARY_DIR}/generated)
if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_rig_plan_tests unit SOURCES rig/rig_plan_test.cpp LIBS rehab_rig_plan)
endif()

# rehab-clinic (docs/COMPONENTS.md "A clinic server"): a mapper per patient of the clinic file, each on its
# patient's domain, in one process; the clinic file's parser is pure (clinic_file.cpp) and unit-tested.
add_library(rehab_clinic_file STATIC clinic/clinic_file.cpp)
target_include_directories(rehab_clinic_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/clinic)
target_link_libraries(rehab_clinic_file PUBLIC rehab::components_runtime PRIVATE rehab_warnings)
add_executable(rehab-clinic clinic/clinic_main.cpp)
target_link_libraries(rehab-clinic PRIVATE rehab_clinic_file rehab_rig_plan rehab_mapper_component CLI11::CLI11
                                           rehab_cli_usage rehab_warnings)
target_compile_definitions(rehab-clinic PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
target_include_directories(rehab-clinic PRIVATE ${PROJECT_BINARY_DIR}/generated)
if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_clinic_file_tests unit SOURCES clinic/clinic_file_test.cpp LIBS rehab_clinic_file)
endif()
