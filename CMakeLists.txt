cmake_minimum_required(VERSION 3.25)
project(rehab_rig VERSION 0.2.0 LANGUAGES CXX
        DESCRIPTION "Self-service lower-limb rehabilitation rig: arm-driven exoskeleton gait")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(REHAB_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(REHAB_BUILD_TESTS "Build the test suite" ON)
# libFuzzer targets of every parser (tests/fuzz; `tools/rig fuzz` builds them in build-fuzz/). Everything is
# compiled with coverage for libFuzzer and ASan + UBSan, so that a finding in any library is seen.
option(REHAB_FUZZ "Build the libFuzzer targets of every parser (clang only)" OFF)
if(REHAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "REHAB_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  enable_testing()
endif()

# Every dependency is a Debian 12 package; the list lives in tools/rig.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_library(rehab_warnings INTERFACE)
target_compile_options(rehab_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                $<$<COMPILE_LANGUAGE:CXX>:-Wconversion-null>
                                                $<$<BOOL:${REHAB_WERROR}>:-Werror>)

# Version and source location reach the code through one generated header.
set(REHAB_SOURCE_DIR ${PROJECT_SOURCE_DIR})
configure_file(tools/version.hpp.in ${PROJECT_BINARY_DIR}/generated/rehab/version.hpp @ONLY)

if(REHAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED CONFIG)
  include(GoogleTest)
  # rehab_add_test(NAME LABEL SOURCES... LIBS... [TIMEOUT s] [RUN_SERIAL]): one gtest executable, its cases
  # labelled LABEL; RUN_SERIAL cases run alone (timing-sensitive multi-process tests).
  function(rehab_add_test name label)
    cmake_parse_arguments(ARG "RUN_SERIAL" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
    if(NOT ARG_TIMEOUT)
      set(ARG_TIMEOUT 600)  # seconds per test case; a bounded test passes TIMEOUT lower
    endif()
    add_executable(${name} ${ARG_SOURCES} ${PROJECT_SOURCE_DIR}/tests/support/line_buffered_output.cpp)
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main rehab_warnings)
    target_compile_definitions(${name} PRIVATE REHAB_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                               REHAB_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
    set(serial FALSE)
    if(ARG_RUN_SERIAL)
      set(serial TRUE)
    endif()
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} TIMEOUT ${ARG_TIMEOUT} RUN_SERIAL ${serial}
                         DISCOVERY_TIMEOUT 60)
  endfunction()
endif()

add_subdirectory(core)
# Below tools/ and components/: the command-line habits both share (components/runtime links it).
add_subdirectory(cli_usage)
add_subdirectory(imu)
add_subdirectory(io)
add_subdirectory(calibration)
add_subdirectory(imu/kinematics)
add_subdirectory(components/canopen)  # CAN and CANopen: no DDS, the rehab CLI links it
add_subdirectory(tools)
if(REHAB_BUILD_TESTS)
  add_subdirectory(tests)
endif()

option(REHAB_BUILD_DDS "Build the DDS components" ON)
if(REHAB_BUILD_DDS)
  add_subdirectory(idl)
  add_subdirectory(components)
  add_subdirectory(tools/bench)
  if(REHAB_BUILD_TESTS)
    # A second DDS vendor (Eclipse Cyclone DDS) reads and writes our topics: the wire format is standard.
    option(REHAB_BUILD_INTEROP "Build the Cyclone DDS interop test (needs cyclonedds-dev cyclonedds-tools)" ON)
    if(REHAB_BUILD_INTEROP)
      add_subdirectory(tests/interop)
    endif()
    add_subdirectory(tests/dds)
  endif()
  if(REHAB_BUILD_TESTS OR REHAB_FUZZ)
    add_subdirectory(tests/fuzz)
  endif()
endif()
