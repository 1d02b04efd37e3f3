# rehab-console (docs/CONSOLE.md): the operator page and the Foxglove WebSocket protocol on one port.
find_path(WEBSOCKETPP_INCLUDE_DIR websocketpp/server.hpp)
find_path(ASIO_INCLUDE_DIR asio.hpp)
if(NOT WEBSOCKETPP_INCLUDE_DIR OR NOT ASIO_INCLUDE_DIR)
  message(FATAL_ERROR "rehab-console needs websocketpp and standalone asio: apt-get install libwebsocketpp-dev "
                      "libasio-dev (tools/rig installs them)")
endif()
find_package(Threads REQUIRED)

# The wire formats (protocol.hpp) and the status frame (status.hpp): no sockets, no DDS.
add_library(rehab_console_protocol STATIC src/protocol.cpp src/status.cpp)
target_include_directories(rehab_console_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_console_protocol PUBLIC rehab::components_runtime
                      PRIVATE nlohmann_json::nlohmann_json rehab_warnings)

add_library(rehab_console_web STATIC src/web_server.cpp)
target_include_directories(rehab_console_web PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src
                           SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR} ${ASIO_INCLUDE_DIR})
target_compile_definitions(rehab_console_web PRIVATE ASIO_STANDALONE)
target_link_libraries(rehab_console_web PUBLIC rehab_console_protocol rehab::core Threads::Threads
                      PRIVATE rehab_warnings)

add_library(rehab_console_component STATIC console_component.cpp)
target_include_directories(rehab_console_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(rehab_console_component PUBLIC rehab::components_runtime
                      PRIVATE rehab_console_web rehab_console_protocol rehab::bag rehab::io rehab_warnings)
target_compile_definitions(rehab_console_component PRIVATE REHAB_CONSOLE_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")
add_executable(rehab-console main.cpp)
target_link_libraries(rehab-console PRIVATE rehab_console_component rehab_warnings)

if(REHAB_BUILD_TESTS)
  add_subdirectory(test)
endif()
