# cmake -DPROGRAM=<path> -DARGS="a;b;c" -DEXPECT=<code> [-DEXPECT_OUTPUT=<regex>] -P expect_exit.cmake
# Runs PROGRAM with ARGS and fails unless it exits with EXPECT and (when given) its
# stdout+stderr match EXPECT_OUTPUT. (ctest's WILL_FAIL cannot tell exit 1 from exit 2,
# and PASS_REGULAR_EXPRESSION would ignore the exit code altogether.)
execute_process(COMMAND ${PROGRAM} ${ARGS} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT code STREQUAL "${EXPECT}")
  message(FATAL_ERROR "expected exit ${EXPECT}, got ${code}")
endif()
if(DEFINED EXPECT_OUTPUT AND NOT "${out}${err}" MATCHES "${EXPECT_OUTPUT}")
  message(FATAL_ERROR "output does not match '${EXPECT_OUTPUT}'")
endif()
