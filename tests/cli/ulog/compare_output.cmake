# Runs `kestrel` with ARGS ('|'-separated) and compares its stdout with a reference file after
# stripping leading and trailing whitespace from both (as pyulog's own test does):
#   cmake -DKESTREL=... -DARGS="ulog|info|-v|x.ulg" -DREFERENCE=x_info.txt -P compare_output.cmake
# Prints "not found: skipped" and returns when the reference data is absent: the test's
# SKIP_REGULAR_EXPRESSION makes that a skip. (cmake_language(EXIT 77) needs CMake 3.29;
# Debian 12 has 3.25, where it is an error.)
if(NOT EXISTS "${REFERENCE}")
  message("reference ${REFERENCE} not found: skipped")
  return()
endif()
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND ${KESTREL} ${args} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT code STREQUAL "0")
  message(FATAL_ERROR "kestrel ${ARGS}: exit ${code}\n${err}")
endif()
file(READ "${REFERENCE}" ref)
string(STRIP "${out}" out)
string(STRIP "${ref}" ref)
if(NOT out STREQUAL ref)
  file(WRITE "${REFERENCE_OUT}" "${out}\n")
  message(FATAL_ERROR "kestrel ${ARGS}: output differs from ${REFERENCE}; ours is in ${REFERENCE_OUT}"
                      " (diff them)")
endif()
message("kestrel ${ARGS}: identical to ${REFERENCE}")
