# Runs fastddsgen on one IDL file and keeps only that file's four outputs.
# fastddsgen (2.3) writes every included IDL's code flat into -d as well; the includes it emits are
# "<pkg>/msg/<Name>.h", so each file's own outputs are copied to OUT_DIR/<pkg>/msg/ and the rest dropped.
#
#   cmake -DFASTDDSGEN=... -DIDL_ROOT=... -DIDL=<pkg>/msg/<Name>.idl -DOUT_DIR=... -DSCRATCH=... -P run_fastddsgen.cmake
foreach(var FASTDDSGEN IDL_ROOT IDL OUT_DIR SCRATCH)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_fastddsgen.cmake: ${var} is not set")
  endif()
endforeach()

get_filename_component(name "${IDL}" NAME_WE)
get_filename_component(rel_dir "${IDL}" DIRECTORY)
file(REMOVE_RECURSE "${SCRATCH}")
file(MAKE_DIRECTORY "${SCRATCH}")
# -t: fastddsgen preprocesses into /tmp/<Name>.idl by default, so two builds on one machine generating the
# same IDL at once read each other's file (and emit the other tree's absolute include paths): the scratch
# folder of this build and IDL instead.
execute_process(
  COMMAND "${FASTDDSGEN}" -typeros2 -replace -t "${SCRATCH}" -I "${IDL_ROOT}" -d "${SCRATCH}" "${IDL_ROOT}/${IDL}"
  WORKING_DIRECTORY "${IDL_ROOT}"
  RESULT_VARIABLE rc
  OUTPUT_VARIABLE out
  ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fastddsgen failed on ${IDL} (exit ${rc}):\n${out}")
endif()
file(MAKE_DIRECTORY "${OUT_DIR}/${rel_dir}")
foreach(suffix .h .cxx PubSubTypes.h PubSubTypes.cxx)
  if(NOT EXISTS "${SCRATCH}/${name}${suffix}")
    message(FATAL_ERROR "fastddsgen did not write ${name}${suffix} for ${IDL}:\n${out}")
  endif()
  file(COPY_FILE "${SCRATCH}/${name}${suffix}" "${OUT_DIR}/${rel_dir}/${name}${suffix}" ONLY_IF_DIFFERENT)
endforeach()
file(REMOVE_RECURSE "${SCRATCH}")
