# End-to-end tests of the `rehab` binary on the bundled data (label: integration).
rehab_add_test(rehab_cli_tests integration SOURCES cli_test.cpp LIBS rehab::io nlohmann_json::nlohmann_json)
add_dependencies(rehab_cli_tests rehab)
# With the DDS components: the safety cases (the envelope's limits file, the mapper's model check).
if(NOT DEFINED REHAB_BUILD_DDS OR REHAB_BUILD_DDS)
  target_link_libraries(rehab_cli_tests PRIVATE rehab::safety)
  target_compile_definitions(rehab_cli_tests PRIVATE REHAB_HAVE_DDS
                             REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
  add_dependencies(rehab_cli_tests rehab-mapper rehab-rig)
endif()

# `rehab imu benchmark` end to end on the bundled BROAD trial (docs/IMU.md).
rehab_add_test(rehab_imu_benchmark_cli_tests integration SOURCES imu_benchmark_cli_test.cpp
               LIBS nlohmann_json::nlohmann_json)
add_dependencies(rehab_imu_benchmark_cli_tests rehab)
# rehab imu synth | calibrate | angles (the bags need the DDS build's bag library).
if(NOT DEFINED REHAB_BUILD_DDS OR REHAB_BUILD_DDS)
  rehab_add_test(rehab_imu_cli_tests integration SOURCES imu_cli_test.cpp LIBS rehab::io TIMEOUT 300)
  add_dependencies(rehab_imu_cli_tests rehab)
  # The real qmt recording through import-qmt, calibrate --from-walk, angles: plausible gait, cycles found.
  rehab_add_test(rehab_imu_qmt_tests integration SOURCES imu_qmt_test.cpp LIBS rehab::io rehab::calibration
                 TIMEOUT 300)
  add_dependencies(rehab_imu_qmt_tests rehab)
endif()
