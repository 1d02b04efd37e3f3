# rehab-console's tests (docs/CONSOLE.md). Unit: the wire formats and status frame. Integration (domain 75):
# the protocol against a replayed session; fault (domain 76): the console killed, a client that never reads.
rehab_add_test(rehab_console_unit_tests unit SOURCES protocol_test.cpp ros2msg_cdr_test.cpp
               LIBS rehab_console_protocol rehab::bag nlohmann_json::nlohmann_json)

# The multi-process tests: the real components on loopback (tests/dds/harness.hpp), clients made with
# websocketpp. Run alone: they assert that every sample of 100 Hz streams arrives, on a 2-core machine.
set(console_test_libs rehab::bag rehab::components_runtime rehab::calibration rehab::io nlohmann_json::nlohmann_json
    Threads::Threads)
set(label_protocol integration)
set(label_fault fault)
set(label_security security)  # domain 78: the console with --secure as its own identity
foreach(test IN ITEMS protocol fault security)
  set(label ${label_${test}})
  rehab_add_test(rehab_console_${test}_tests ${label} TIMEOUT 180 RUN_SERIAL SOURCES console_${test}_test.cpp
                 LIBS ${console_test_libs})
  target_include_directories(rehab_console_${test}_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/dds
                             SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR} ${ASIO_INCLUDE_DIR})
  target_compile_definitions(rehab_console_${test}_tests PRIVATE ASIO_STANDALONE
                             REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
  add_dependencies(rehab_console_${test}_tests rehab rehab-console rehab-sensor-bridge rehab-mapper
                   rehab-actuator-bridge)
endforeach()

# The operator page in headless Chromium during a live loopback session (integration, domain 77;
# docs/CONSOLE-page.md). Run alone: Chromium beside a 100 Hz walking session takes most of a 2-core machine.
rehab_add_test(rehab_console_browser_tests integration TIMEOUT 240 RUN_SERIAL SOURCES browser_test.cpp
               LIBS ${console_test_libs})
target_include_directories(rehab_console_browser_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/dds
                           SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR} ${ASIO_INCLUDE_DIR})
target_compile_definitions(rehab_console_browser_tests PRIVATE ASIO_STANDALONE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config"
                           REHAB_CONSOLE_WEB_DIR="${PROJECT_SOURCE_DIR}/components/console/web")
add_dependencies(rehab_console_browser_tests rehab rehab-console rehab-sensor-bridge rehab-mapper
                 rehab-actuator-bridge rehab-calibration)
