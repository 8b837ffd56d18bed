# `kestrel replay SEQ` on the real TUM RGB-D sequence and its bad inputs (docs/replay.md).
add_test(NAME cli_replay COMMAND ${CMAKE_CURRENT_LIST_DIR}/replay.sh $<TARGET_FILE:kestrel>
         ${KESTREL_DATA_DIR})
set_tests_properties(cli_replay PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77)
