# The operator page in headless Chromium during a live loopback session (label integration, DDS domain 77;
# components/console/test/browser_test.cpp). Included by components/console/test/CMakeLists.txt. Run alone:
# Chromium beside a 100 Hz walking session takes most of a 2-core machine.
rehab_add_test(rehab_console_browser_tests integration TIMEOUT 240 RUN_SERIAL
               SOURCES ${CMAKE_CURRENT_LIST_DIR}/../test/browser_test.cpp
               LIBS rehab::components_runtime rehab::calibration rehab::io nlohmann_json::nlohmann_json
                    Threads::Threads)
target_include_directories(rehab_console_browser_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/dds
                           SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR} ${ASIO_INCLUDE_DIR})
target_compile_definitions(rehab_console_browser_tests PRIVATE ASIO_STANDALONE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config"
                           REHAB_CONSOLE_WEB_DIR="${CMAKE_CURRENT_LIST_DIR}")
add_dependencies(rehab_console_browser_tests rehab rehab-console rehab-sensor-bridge rehab-mapper
                 rehab-actuator-bridge)
