# rehab::msgs: the DDS topic types. Every IDL here is compiled by fastddsgen (-typeros2: ROS 2 type names
# such as sensor_msgs::msg::dds_::JointState_) at build time into the build tree; generated code is never
# committed. Layout as in ROS 2: <package>/msg/<Name>.idl -> <build>/idl/gen/<package>/msg/<Name>.h.
find_program(REHAB_FASTDDSGEN fastddsgen REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)

set(rehab_idl_files
  builtin_interfaces/msg/Time.idl
  builtin_interfaces/msg/Duration.idl
  std_msgs/msg/Header.idl
  sensor_msgs/msg/JointState.idl
  geometry_msgs/msg/Quaternion.idl
  geometry_msgs/msg/Vector3.idl
  sensor_msgs/msg/Imu.idl
  trajectory_msgs/msg/JointTrajectoryPoint.idl
  trajectory_msgs/msg/JointTrajectory.idl
  diagnostic_msgs/msg/KeyValue.idl
  diagnostic_msgs/msg/DiagnosticStatus.idl
  diagnostic_msgs/msg/DiagnosticArray.idl
  rehab_msgs/msg/LifecycleCommand.idl
  rehab_msgs/msg/CalibrationModel.idl
  rehab_msgs/msg/ActuatorSafety.idl
)

# Also the source of the .msg texts the MCAP writer embeds (components/bag, tools/idl_to_msg.cpp).
set(REHAB_IDL_ROOT ${CMAKE_CURRENT_SOURCE_DIR} PARENT_SCOPE)
set(REHAB_IDL_FILES ${rehab_idl_files} PARENT_SCOPE)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(all_idl)
foreach(idl IN LISTS rehab_idl_files)
  list(APPEND all_idl ${CMAKE_CURRENT_SOURCE_DIR}/${idl})
endforeach()

set(gen_sources)
foreach(idl IN LISTS rehab_idl_files)
  get_filename_component(name ${idl} NAME_WE)
  get_filename_component(rel_dir ${idl} DIRECTORY)
  string(REPLACE "/" "_" scratch_name ${rel_dir}_${name})
  set(out ${gen_dir}/${rel_dir}/${name})
  add_custom_command(
    OUTPUT ${out}.h ${out}.cxx ${out}PubSubTypes.h ${out}PubSubTypes.cxx
    COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${REHAB_FASTDDSGEN} -DIDL_ROOT=${CMAKE_CURRENT_SOURCE_DIR}
            -DIDL=${idl} -DOUT_DIR=${gen_dir} -DSCRATCH=${CMAKE_CURRENT_BINARY_DIR}/scratch/${scratch_name}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/run_fastddsgen.cmake
    # Any IDL may include any other: regenerate on a change to any of them.
    DEPENDS ${all_idl} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/run_fastddsgen.cmake
    COMMENT "fastddsgen ${idl}"
    VERBATIM)
  list(APPEND gen_sources ${out}.cxx ${out}PubSubTypes.cxx)
endforeach()

add_library(rehab_msgs STATIC ${gen_sources})
add_library(rehab::msgs ALIAS rehab_msgs)
# Generated code is not ours: no -Werror, no warnings (our own code keeps rehab_warnings).
target_compile_options(rehab_msgs PRIVATE -w)
set_target_properties(rehab_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(rehab_msgs SYSTEM PUBLIC ${gen_dir})
target_link_libraries(rehab_msgs PUBLIC fastrtps fastcdr)
