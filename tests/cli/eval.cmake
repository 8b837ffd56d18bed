# `kestrel eval`: the same sweep twice gives identical result files; shards merge back
# into the whole sweep; bad options exit 2. A tiny sweep (2 flights of a 12 m course).
# On the user's scenes (--scenes): 6 flights of a 10 m course.
get_property(kestrel_linked_plugins GLOBAL PROPERTY KESTREL_PLUGINS)
set(KESTREL_FLIGHT_PLUGINS_BUILT TRUE)
foreach(p camera perception mpc dynamics collision_monitor logger)
  if(NOT kestrel_linked_plugins MATCHES "${p}")
    set(KESTREL_FLIGHT_PLUGINS_BUILT FALSE)
  endif()
endforeach()
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_eval_determinism COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/eval_determinism.sh
           ${CMAKE_BINARY_DIR}/kestrel ${KESTREL_ROOT}/executive/examples/forest.yaml ${CMAKE_BINARY_DIR}/test_eval)
  set_tests_properties(cli_eval_determinism PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "eval determinism: OK")
  add_test(NAME cli_eval_scenes COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/eval_scenes.sh
           ${CMAKE_BINARY_DIR}/kestrel ${KESTREL_ROOT} ${CMAKE_BINARY_DIR}/test_eval_scenes)
  set_tests_properties(cli_eval_scenes PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "eval scenes test: OK")
  set(expect_exit ${CMAKE_CURRENT_LIST_DIR}/model_check/expect_exit.cmake)
  add_test(NAME cli_eval_exit_2_bad_ablation COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=eval;--ablations;gt,nope;--out;${CMAKE_BINARY_DIR}/test_eval_bad" -DEXPECT=2
    "-DEXPECT_OUTPUT=unknown ablation 'nope'" -P ${expect_exit})
  add_test(NAME cli_eval_exit_2_bad_shard COMMAND ${CMAKE_COMMAND} -DPROGRAM=${CMAKE_BINARY_DIR}/kestrel
    "-DARGS=eval;--shard;3/2;--out;${CMAKE_BINARY_DIR}/test_eval_bad" -DEXPECT=2 "-DEXPECT_OUTPUT=--shard" -P ${expect_exit})
endif()
# The sweep's result files read back (results.json through merge_sweeps, summary.json).
kestrel_test(eval_results_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/eval_results_test.cpp DEPS kestrel_flight)
