# rehab-console's tests (docs/CONSOLE.md). Unit: the wire formats and status frame. Integration (domain 75):
# the protocol against a replayed session; fault (domain 76): the console killed, a client that never reads.
rehab_add_test(rehab_console_unit_tests unit SOURCES protocol_test.cpp ros2msg_cdr_test.cpp
               LIBS rehab_console_protocol rehab::bag nlohmann_json::nlohmann_json)

# The page helper's headless-browser test (domain 77), kept beside the page until it joins this file.
include(${CMAKE_CURRENT_LIST_DIR}/../web/browser_test.cmake OPTIONAL)
