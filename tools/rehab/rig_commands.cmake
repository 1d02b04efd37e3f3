# `rehab launch` (always); `rehab topic`, `lifecycle`, `record`, `play`, `bag` and bag inputs of evaluate/report
# (with the DDS components, linked with their runtime library).
target_sources(rehab_cli_lib PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_launch.cpp)
target_link_libraries(rehab_cli_lib PRIVATE yaml-cpp)
if(NOT DEFINED REHAB_BUILD_DDS OR REHAB_BUILD_DDS)
  target_sources(rehab_cli_lib PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_topic.cpp ${CMAKE_CURRENT_LIST_DIR}/cmd_lifecycle.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/cmd_bag.cpp ${CMAKE_CURRENT_LIST_DIR}/dds_cli.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/cmd_safety.cpp)
  target_link_libraries(rehab_cli_lib PRIVATE rehab::components_runtime rehab::bag rehab::safety)
  target_compile_definitions(rehab_cli_lib PRIVATE REHAB_HAVE_DDS
                             REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
endif()
