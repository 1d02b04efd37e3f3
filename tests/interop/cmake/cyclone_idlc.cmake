# Compiles some of our IDL files (idl/) with Cyclone DDS's idlc under the ROS 2 DDS type names.
# fastddsgen -typeros2 names sensor_msgs::msg::JointState "sensor_msgs::msg::dds_::JointState_" on the wire;
# idlc has no such switch, so each IDL is first rewritten into the build tree as rosidl_generator_dds_idl
# writes it for rmw_cyclonedds: the msg module's content goes into a module dds_, every struct gets a
# trailing underscore and every qualified reference <pkg>::msg::<Name> becomes <pkg>::msg::dds_::<Name>_.
# Then idlc compiles each rewritten file into OUT_DIR/<pkg>/msg/<Name>.{c,h}.
#
#   cmake -DIDLC=/usr/bin/idlc -DIDL_ROOT=idl -DIDLS=std_msgs/msg/Header.idl,sensor_msgs/msg/JointState.idl
#         -DMANGLED_DIR=... -DOUT_DIR=... -P cyclone_idlc.cmake
#
# Only the layout of idl/ is supported (one msg module per file, references to other types fully
# qualified); anything else fails here or in idlc, never silently.
foreach(var IDLC IDL_ROOT IDLS MANGLED_DIR OUT_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "cyclone_idlc.cmake: ${var} is not set")
  endif()
endforeach()
string(REPLACE "," ";" idls "${IDLS}")

set(ident "[A-Za-z_][A-Za-z0-9_]*")
set(ws "[ \t\r\n]")

# The text of `idl` with its msg module's content wrapped in module dds_ and the ROS 2 names mangled.
function(mangle_ros2_idl idl out_var)
  file(READ "${IDL_ROOT}/${idl}" text)
  string(REGEX REPLACE "/\\*([^*]|\\*+[^*/])*\\*+/" "" text "${text}")
  string(REGEX REPLACE "//[^\n]*" "" text "${text}")
  string(REGEX MATCHALL "module${ws}+msg${ws}*{" opens "${text}")
  list(LENGTH opens n_opens)
  if(NOT n_opens EQUAL 1)
    message(FATAL_ERROR "${IDL_ROOT}/${idl}: expected exactly one 'module msg {', found ${n_opens}")
  endif()
  string(REGEX MATCH "^(.*module${ws}+msg${ws}*{)" head "${text}")
  string(LENGTH "${head}" body_begin)
  string(LENGTH "${text}" length)
  # The msg module's closing brace: first point where the braces opened after it are all closed.
  set(depth 1)
  set(i ${body_begin})
  while(depth GREATER 0)
    if(i GREATER_EQUAL length)
      message(FATAL_ERROR "${IDL_ROOT}/${idl}: 'module msg {' is never closed")
    endif()
    string(SUBSTRING "${text}" ${i} 1 c)
    if(c STREQUAL "{")
      math(EXPR depth "${depth} + 1")
    elseif(c STREQUAL "}")
      math(EXPR depth "${depth} - 1")
    endif()
    math(EXPR i "${i} + 1")
  endwhile()
  math(EXPR body_end "${i} - 1")
  math(EXPR body_length "${body_end} - ${body_begin}")
  string(SUBSTRING "${text}" ${body_begin} ${body_length} body)
  string(SUBSTRING "${text}" ${body_end} -1 tail)
  string(REGEX MATCHALL "struct${ws}+${ident}" structs "${body}")
  if(NOT structs)
    message(FATAL_ERROR "${IDL_ROOT}/${idl}: no struct in module msg")
  endif()
  string(REGEX REPLACE "(struct${ws}+${ident})" "\\1_" body "${body}")
  set(text "${head} module dds_ {${body}};\n${tail}")
  string(REGEX REPLACE "(${ident})::msg::(${ident})" "\\1::msg::dds_::\\2_" text "${text}")
  set(${out_var} "${text}" PARENT_SCOPE)
endfunction()

# Every file first: each may include the others.
foreach(idl IN LISTS idls)
  mangle_ros2_idl("${idl}" text)
  set(generated "// Generated at build time by tests/interop/cmake/cyclone_idlc.cmake from idl/${idl}.\n${text}")
  file(WRITE "${MANGLED_DIR}/${idl}" "${generated}")
endforeach()

foreach(idl IN LISTS idls)
  get_filename_component(rel_dir "${idl}" DIRECTORY)
  file(MAKE_DIRECTORY "${OUT_DIR}/${rel_dir}")
  # -x final: the extensibility fastddsgen 2.3 gives every struct (XCDR1, no DHEADER).
  execute_process(
    COMMAND "${IDLC}" -x final -I "${MANGLED_DIR}" -o "${OUT_DIR}/${rel_dir}" "${MANGLED_DIR}/${idl}"
    RESULT_VARIABLE rc
    OUTPUT_VARIABLE out
    ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "idlc failed on ${MANGLED_DIR}/${idl} (from ${IDL_ROOT}/${idl}, exit ${rc}):\n${out}")
  endif()
endforeach()
