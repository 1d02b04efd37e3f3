# rehab-cyclone-peer: the Eclipse Cyclone DDS side of the wire-format interop test
# (tests/dds/cyclone_interop_test.cpp). Its types are compiled at build time by Cyclone's idlc from the same
# IDL files as rehab::msgs, renamed to the ROS 2 DDS type names first (cmake/cyclone_idlc.cmake); nothing
# generated is committed. Built only with REHAB_BUILD_INTEROP (default ON), and then Cyclone is required.
find_package(CycloneDDS 0.10 CONFIG QUIET)
find_program(REHAB_IDLC idlc)
if(NOT CycloneDDS_FOUND OR NOT REHAB_IDLC)
  message(FATAL_ERROR
          "REHAB_BUILD_INTEROP: the Cyclone DDS interop test needs Eclipse Cyclone DDS 0.10 and its idlc: "
          "install the Debian packages cyclonedds-dev cyclonedds-tools (tools/rig build does), "
          "or configure with -DREHAB_BUILD_INTEROP=OFF to leave the interop test out. "
          "(CycloneDDSConfig.cmake: ${CycloneDDS_DIR}; idlc: ${REHAB_IDLC})")
endif()
enable_language(C)

# Only the types the test exchanges, with what they include.
set(interop_idl_files
  builtin_interfaces/msg/Time.idl
  std_msgs/msg/Header.idl
  sensor_msgs/msg/JointState.idl
  rehab_msgs/msg/LifecycleCommand.idl
)
set(idl_root ${PROJECT_SOURCE_DIR}/idl)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(idl_paths)
set(gen_sources)
set(gen_headers)
foreach(idl IN LISTS interop_idl_files)
  list(APPEND idl_paths ${idl_root}/${idl})
  string(REGEX REPLACE "\\.idl$" "" stem ${idl})
  list(APPEND gen_sources ${gen_dir}/${stem}.c)
  list(APPEND gen_headers ${gen_dir}/${stem}.h)
endforeach()
string(REPLACE ";" "," idl_arg "${interop_idl_files}")
add_custom_command(
  OUTPUT ${gen_sources} ${gen_headers}
  COMMAND ${CMAKE_COMMAND} -DIDLC=${REHAB_IDLC} -DIDL_ROOT=${idl_root} -DIDLS=${idl_arg}
          -DMANGLED_DIR=${CMAKE_CURRENT_BINARY_DIR}/idl -DOUT_DIR=${gen_dir}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/cyclone_idlc.cmake
  DEPENDS ${idl_paths} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/cyclone_idlc.cmake
  COMMENT "idlc (Cyclone DDS) on the ROS 2 names of ${idl_arg}"
  VERBATIM)

add_executable(rehab-cyclone-peer cyclone_peer.c ${gen_sources})
set_target_properties(rehab-cyclone-peer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON
                                                    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
target_include_directories(rehab-cyclone-peer SYSTEM PRIVATE ${gen_dir})
# Our own C source gets the project's warnings; idlc's output and Cyclone's headers (SYSTEM) do not.
target_link_libraries(rehab-cyclone-peer PRIVATE CycloneDDS::ddsc rehab_warnings)
set_source_files_properties(${gen_sources} PROPERTIES COMPILE_OPTIONS -w)
