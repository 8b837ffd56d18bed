# Runs `kestrel` with ARGS ('|'-separated) and checks its exit code and output:
#   cmake -DKESTREL=... -DARGS="verify|x|--json" -DEXPECT_CODE=0 [-DEXPECT_OUT=regex] [-DEXPECT_ERR=regex] -P expect_exit.cmake
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND ${KESTREL} ${args} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT code STREQUAL "${EXPECT_CODE}")
  message(FATAL_ERROR "kestrel ${ARGS}: exit ${code}, expected ${EXPECT_CODE}\nstdout:\n${out}\nstderr:\n${err}")
endif()
if(DEFINED EXPECT_OUT AND NOT out MATCHES "${EXPECT_OUT}")
  message(FATAL_ERROR "kestrel ${ARGS}: stdout does not match '${EXPECT_OUT}':\n${out}")
endif()
if(DEFINED EXPECT_ERR AND NOT err MATCHES "${EXPECT_ERR}")
  message(FATAL_ERROR "kestrel ${ARGS}: stderr does not match '${EXPECT_ERR}':\n${err}")
endif()
