# cmake -DEXPECT=<code> -DARGS="a;b;c" -DPROGRAM=<path> -P expect_exit.cmake
# Runs PROGRAM with ARGS and fails unless it exits with EXPECT (ctest's WILL_FAIL cannot
# tell exit 1 from exit 2).
execute_process(COMMAND ${PROGRAM} ${ARGS} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT code STREQUAL "${EXPECT}")
  message(FATAL_ERROR "expected exit ${EXPECT}, got ${code}")
endif()
