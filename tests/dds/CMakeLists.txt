# DDS integration tests (label integration): the real component processes on loopback, each test on its own
# DDS domain id, bounded by timeouts and killing its children on failure. Run alone: the pipeline test replays
# at x4 and asserts nothing lost with the streams' 200-sample (0.5 s at that rate) history, which a mapper
# starved by other tests' processes (the security tests' handshakes) was seen to exceed.
rehab_add_test(rehab_dds_tests integration TIMEOUT 240 RUN_SERIAL SOURCES pipeline_test.cpp calibration_test.cpp model_check_test.cpp
               session_end_test.cpp
               LIBS rehab::components_runtime rehab::calibration rehab::io rehab::safety rehab_udp_datagram
                    rehab_udp_socket)
target_compile_definitions(rehab_dds_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
add_dependencies(rehab_dds_tests rehab rehab-sensor-bridge rehab-mapper rehab-actuator-bridge rehab-calibration rehab-rig)

# The harness's hold on the processes the DDS tests start (harness.hpp: killed and reaped on every way out,
# a failed assertion, an exception, the test process killed); no DDS.
rehab_add_test(rehab_harness_tests unit TIMEOUT 60 SOURCES harness_test.cpp
               LIBS rehab::components_runtime rehab::io)

# `rehab launch` and `rehab topic` against the real components (domains 90-94).
rehab_add_test(rehab_rig_tools_tests integration TIMEOUT 120 SOURCES rig_tools_test.cpp
               LIBS rehab::components_runtime rehab::calibration rehab::io)
add_dependencies(rehab_rig_tools_tests rehab rehab-sensor-bridge rehab-mapper rehab-actuator-bridge)

# `rehab record|play|bag` and `rehab evaluate|report BAG` against the real components (domains 30-49). Run
# alone, as the pipeline test: it plays a bag at x4 into a recorder and asserts nothing lost, which a recorder
# starved by the other tests' processes was seen to miss (22 samples the middleware reported lost).
find_package(SQLite3 REQUIRED)
# TIMEOUT 600: the recorder start-order test's 50 rounds take 2-3.5 minutes on a loaded 2-core machine, the
# demo's session layout test's 50 rounds (seven processes each) about 6.5 minutes.
rehab_add_test(rehab_bag_dds_tests integration TIMEOUT 600 RUN_SERIAL SOURCES bag_test.cpp
               LIBS rehab::bag rehab::components_runtime rehab::calibration rehab::io SQLite::SQLite3
                    nlohmann_json::nlohmann_json)
target_compile_definitions(rehab_bag_dds_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
add_dependencies(rehab_bag_dds_tests rehab rehab-sensor-bridge rehab-mapper rehab-calibration rehab-actuator-bridge)

# The UDP edges: sensor datagrams into the sensor bridge, drive datagrams out of the actuator bridge, and
# the bridge with the reference drive rehab-drive-sim (domains 50-69). RUN_SERIAL: the CiA 402 test hung
# without output until its timeout in 2 of 5 whole-suite runs on 25 Dec 2026, each time beside the DdsImu,
# Cyclone interop and Security tests, and never alone (cause not found; docs/RELIABILITY.md); its ports are
# free ones taken by bind-and-release, which a test beside it can take in between.
rehab_add_test(rehab_dds_udp_tests integration TIMEOUT 180 RUN_SERIAL SOURCES udp_test.cpp
               LIBS rehab::components_runtime rehab::io rehab_udp_datagram rehab_udp_socket
                    rehab_sample_validator rehab_actuator_sim rehab::safety)
target_compile_definitions(rehab_dds_udp_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
add_dependencies(rehab_dds_udp_tests rehab-sensor-bridge rehab-actuator-bridge rehab-drive-sim)
# (the CiA 402 test among them runs the two over cannelloni on 127.0.0.1, domain 6)

# Wearable IMUs: rehab imu synth|calibrate|angles, then rehab play of the IMU bag into the sensor bridge's
# imu source, the live angles against the offline ones; the mvn source fed hand-built datagrams (domains 85-89).
rehab_add_test(rehab_dds_imu_tests integration TIMEOUT 300 SOURCES imu_test.cpp
               LIBS rehab::components_runtime rehab::io rehab_udp_socket)
target_compile_definitions(rehab_dds_imu_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
add_dependencies(rehab_dds_imu_tests rehab rehab-sensor-bridge)

# The wire format against a second DDS vendor, Eclipse Cyclone DDS (domains 70-79; tests/interop/).
if(REHAB_BUILD_INTEROP)
  rehab_add_test(rehab_interop_tests integration TIMEOUT 180 SOURCES cyclone_interop_test.cpp
                 LIBS rehab::components_runtime rehab::io)
  target_compile_definitions(rehab_interop_tests PRIVATE
                             REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config"
                             REHAB_CYCLONE_PEER="$<TARGET_FILE:rehab-cyclone-peer>")
  add_dependencies(rehab_interop_tests rehab-sensor-bridge rehab-cyclone-peer)
endif()

# Fault tests of the actuator path (label fault, docs/SAFETY.md; domain 95): kill -9, SIGSTOP, crafted
# setpoint streams, the E-stop with the mapper down. Each runs alone: they assert a 30 ms deadline on a
# 2-core machine, which other tests' processes must not eat.
rehab_add_test(rehab_fault_tests fault TIMEOUT 180 RUN_SERIAL SOURCES safety_fault_test.cpp
               LIBS rehab::components_runtime rehab::calibration rehab::io rehab::safety)
target_compile_definitions(rehab_fault_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
add_dependencies(rehab_fault_tests rehab rehab-sensor-bridge rehab-mapper rehab-actuator-bridge rehab-rig)

# DDS-Security (label security, docs/DEPLOYMENT.md "Secure rig"; domains 98-100, and network namespaces
# rr-sec-* of the capture test): keys made with `rehab keys`, the components with --secure.
rehab_add_test(rehab_security_tests security TIMEOUT 240 SOURCES security_test.cpp
               LIBS rehab::bag rehab::components_runtime rehab::calibration rehab::io)
target_compile_definitions(rehab_security_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
add_dependencies(rehab_security_tests rehab rehab-sensor-bridge rehab-mapper rehab-actuator-bridge)

# Multi-host tests (label netns, docs/DEPLOYMENT.md): the three hosts in network namespaces the test makes and
# deletes (netns.hpp; root needed, as in CI), faults on their links. Run alone: they assert a 30 ms deadline
# across the links and run three hosts' processes on the machine's cores.
# rehab-test-lossy-link stands in for tc netem where the kernel has none (lossy_link.cpp).
add_executable(rehab-test-lossy-link lossy_link.cpp)
target_link_libraries(rehab-test-lossy-link PRIVATE rehab_warnings)
set_target_properties(rehab-test-lossy-link PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
rehab_add_test(rehab_netns_tests netns TIMEOUT 180 RUN_SERIAL SOURCES multihost_test.cpp clinic_test.cpp
               LIBS rehab::components_runtime rehab::calibration rehab::io rehab::safety)
target_compile_definitions(rehab_netns_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config"
                           REHAB_LOSSY_LINK="$<TARGET_FILE:rehab-test-lossy-link>")
add_dependencies(rehab_netns_tests rehab rehab-sensor-bridge rehab-mapper rehab-actuator-bridge
                 rehab-test-lossy-link rehab-clinic)
