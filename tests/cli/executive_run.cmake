# `kestrel run` end to end: exit codes, messages and the run folder, using the built
# binary (${CMAKE_BINARY_DIR}/kestrel) on the executive's example schedule.
add_test(NAME cli_run_exit_codes
  COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/run_exit_codes.sh $<TARGET_FILE:kestrel> ${KESTREL_ROOT}
          ${CMAKE_CURRENT_BINARY_DIR}/run_exit_codes)
set_tests_properties(cli_run_exit_codes PROPERTIES TIMEOUT 180)
