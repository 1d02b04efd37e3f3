# DDS integration tests (label integration): the real component processes on loopback, each test on its own
# DDS domain id, bounded by timeouts and killing its children on failure.
rehab_add_test(rehab_dds_tests integration TIMEOUT 240 SOURCES pipeline_test.cpp
               LIBS rehab::components_runtime rehab::calibration rehab::io)
target_compile_definitions(rehab_dds_tests PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
add_dependencies(rehab_dds_tests rehab-sensor-bridge rehab-mapper rehab-actuator-bridge)
