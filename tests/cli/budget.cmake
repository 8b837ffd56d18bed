# `kestrel budget`: exit 1 when a task's p99 exceeds its deadline (a 3 ms busy-wait
# against 2 ms), 0 when within (0.1 ms against 100 ms: no load on a shared machine eats
# that margin), 2 on bad input;
# the nearest-rank summary against a hand count.
if(TARGET kestrel AND TARGET kestrel_flight)
  set(expect_exit ${CMAKE_CURRENT_LIST_DIR}/model_check/expect_exit.cmake)
  add_test(NAME cli_budget_exit_1_over COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=budget;${CMAKE_CURRENT_LIST_DIR}/budget/over_budget.yaml;--out;${CMAKE_BINARY_DIR}/test_budget/over"
    -DEXPECT=1 "-DEXPECT_OUTPUT=slow +100.00 +2.000 .*OVER BUDGET" -P ${expect_exit})
  add_test(NAME cli_budget_exit_0_within COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=budget;${CMAKE_CURRENT_LIST_DIR}/budget/within_budget.yaml;--out;${CMAKE_BINARY_DIR}/test_budget/within"
    -DEXPECT=0 "-DEXPECT_OUTPUT=quick +10.00 +100.000 .* 5  ok" -P ${expect_exit})
  add_test(NAME cli_budget_exit_2_missing COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=budget;${CMAKE_CURRENT_LIST_DIR}/budget/missing.yaml" -DEXPECT=2 "-DEXPECT_OUTPUT=missing.yaml" -P ${expect_exit})
  kestrel_test(budget_summary_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/budget_summary_test.cpp DEPS kestrel_flight)
endif()
