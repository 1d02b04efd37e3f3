# `rehab launch` (always); `rehab topic`, `lifecycle`, `record`, `play`, `bag` and bag inputs of evaluate/report
# (with the DDS components, linked with their runtime library).
# The launch-file parser is a library of its own: its fuzz target (tests/fuzz) links it without the CLI.
add_library(rehab_launch_file STATIC ${CMAKE_CURRENT_LIST_DIR}/launch_file.cpp)
target_include_directories(rehab_launch_file PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(rehab_launch_file PUBLIC rehab::core PRIVATE yaml-cpp rehab_warnings)
if(NOT DEFINED REHAB_BUILD_DDS OR REHAB_BUILD_DDS)
  target_link_libraries(rehab_launch_file PRIVATE rehab_params)  # components/CMakeLists.txt
else()
  target_sources(rehab_launch_file PRIVATE ${PROJECT_SOURCE_DIR}/components/runtime/src/params.cpp)
  target_include_directories(rehab_launch_file PRIVATE ${PROJECT_SOURCE_DIR}/components/runtime/include)
endif()
# The components' own params files: what `rehab launch` checks a node's parameter names against.
target_compile_definitions(rehab_launch_file PRIVATE
                           REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
target_sources(rehab_cli_lib PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_launch.cpp)
target_link_libraries(rehab_cli_lib PRIVATE rehab_launch_file)
if(NOT DEFINED REHAB_BUILD_DDS OR REHAB_BUILD_DDS)
  target_sources(rehab_cli_lib PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_topic.cpp ${CMAKE_CURRENT_LIST_DIR}/cmd_lifecycle.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/cmd_bag.cpp ${CMAKE_CURRENT_LIST_DIR}/dds_cli.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/cmd_safety.cpp ${CMAKE_CURRENT_LIST_DIR}/cmd_keys.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/cmd_discovery_server.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/cmd_imu.cpp)
  target_link_libraries(rehab_cli_lib PRIVATE rehab::components_runtime rehab::bag rehab::safety rehab::security
                                              rehab::imu_arm rehab::io_qmt rehab_imu_calibration_file yaml-cpp)
  target_compile_definitions(rehab_cli_lib PRIVATE REHAB_HAVE_DDS
                             REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
endif()
if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_launch_file_tests unit SOURCES ${CMAKE_CURRENT_LIST_DIR}/test/launch_file_test.cpp
                 LIBS rehab_launch_file)
  target_compile_definitions(rehab_launch_file_tests PRIVATE
                             REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
endif()
