# `kestrel model-check` (needs the `kestrel` target built): exit 0 and a PASS table at the
# reference configuration, exit 1 when RK4 is run past its stability limit, exit 2 on a
# bad argument.
# The tests run the built `kestrel` program: they exist only when its target does.
if(TARGET kestrel)
  set(KESTREL_EXPECT_EXIT ${CMAKE_CURRENT_LIST_DIR}/model_check/expect_exit.cmake)
  add_test(NAME cli_model_check COMMAND ${CMAKE_BINARY_DIR}/kestrel model-check)
  set_tests_properties(cli_model_check PROPERTIES
    PASS_REGULAR_EXPRESSION "random 10 s +error[^\n]*PASS.*slope [34]\\.[0-9]+.*model-check: PASS")
  add_test(NAME cli_model_check_drag_json COMMAND ${CMAKE_BINARY_DIR}/kestrel model-check --drag on --substeps 4 --json)
  set_tests_properties(cli_model_check_drag_json PROPERTIES PASS_REGULAR_EXPRESSION "\"drag\": true.*\"pass\": true\n}")
  add_test(NAME cli_model_check_exit_0 COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=model-check;--dt;0.033;--substeps;4" -DEXPECT=0 -P ${KESTREL_EXPECT_EXIT})
  add_test(NAME cli_model_check_exit_1_unstable COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=model-check;--dt;0.2" -DEXPECT=1 "-DEXPECT_OUTPUT=model-check: FAIL" -P ${KESTREL_EXPECT_EXIT})
  add_test(NAME cli_model_check_exit_2_bad_arg COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=model-check;--drag;maybe" -DEXPECT=2 "-DEXPECT_OUTPUT=--drag" -P ${KESTREL_EXPECT_EXIT})
endif()
