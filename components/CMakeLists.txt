# The DDS component set (docs/COMPONENTS.md): each component its own process, build/bin/rehab-<name>.
find_package(fastrtps 2.9 REQUIRED)

# Shared runtime: XML profiles, params, lifecycle, diagnostics, signals.
add_library(rehab_components_runtime STATIC
  runtime/src/lifecycle.cpp
  runtime/src/params.cpp
  runtime/src/messages.cpp
  runtime/src/dds.cpp
  runtime/src/node.cpp
)
add_library(rehab::components_runtime ALIAS rehab_components_runtime)
target_include_directories(rehab_components_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include)
target_compile_definitions(rehab_components_runtime
                           PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
target_link_libraries(rehab_components_runtime PUBLIC rehab::msgs rehab::core fastrtps
                                               PRIVATE yaml-cpp CLI11::CLI11 rehab_warnings)

# The simulated exoskeleton backend of the actuator bridge: pure, unit-tested.
add_library(rehab_actuator_sim STATIC actuator_bridge/actuator_sim.cpp)
target_include_directories(rehab_actuator_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/actuator_bridge)
target_link_libraries(rehab_actuator_sim PRIVATE rehab_warnings)

function(rehab_add_component name)
  add_executable(rehab-${name} ${ARGN})
  target_link_libraries(rehab-${name} PRIVATE rehab::components_runtime rehab_warnings)
endfunction()

add_subdirectory(bag)

rehab_add_component(sensor-bridge sensor_bridge/main.cpp)
target_link_libraries(rehab-sensor-bridge PRIVATE rehab::io)
rehab_add_component(mapper mapper/main.cpp)
target_link_libraries(rehab-mapper PRIVATE rehab::io)
rehab_add_component(calibration calibration/main.cpp)
target_link_libraries(rehab-calibration PRIVATE rehab::calibration rehab::io)
target_include_directories(rehab-calibration PRIVATE ${PROJECT_BINARY_DIR}/generated)
rehab_add_component(actuator-bridge actuator_bridge/main.cpp)
target_link_libraries(rehab-actuator-bridge PRIVATE rehab_actuator_sim)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_components_tests unit
    SOURCES runtime/test/lifecycle_test.cpp runtime/test/params_test.cpp runtime/test/messages_test.cpp
            actuator_bridge/actuator_sim_test.cpp
    LIBS rehab::components_runtime rehab_actuator_sim)
endif()
