# Everyday use of `kestrel run`: `kestrel params` and the command line's parameter checks
# (executive/param_catalog.hpp).
get_property(kestrel_linked_plugins GLOBAL PROPERTY KESTREL_PLUGINS)
if(KESTREL_FLIGHT_PLUGINS_BUILT)
  kestrel_test(params_catalog_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/params_catalog_test.cpp
               DEPS kestrel_executive ${kestrel_linked_plugins})
endif()
if(TARGET kestrel AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_params COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/params.sh $<TARGET_FILE:kestrel>
           ${KESTREL_ROOT}/executive/examples/forest.yaml ${CMAKE_CURRENT_BINARY_DIR}/params)
  set_tests_properties(cli_params PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "params test: OK")
endif()
# One outcome per run (console, exit code, summary.json) and the run folder's clean start.
if(TARGET kestrel AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_run_outcome COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/run_outcome.sh
           $<TARGET_FILE:kestrel> ${KESTREL_ROOT}/executive/examples/forest.yaml
           ${CMAKE_CURRENT_BINARY_DIR}/run_outcome)
  set_tests_properties(cli_run_outcome PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "run outcome test: OK")
endif()
# Budget overruns beside deadline misses: table, timing.csv, summary.json, as `kestrel budget`.
if(TARGET kestrel AND TARGET kestrel_flight)
  add_test(NAME cli_run_timing_verdict COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/timing_verdict.sh
           $<TARGET_FILE:kestrel> ${CMAKE_CURRENT_LIST_DIR}/budget ${CMAKE_CURRENT_BINARY_DIR}/timing_verdict)
  set_tests_properties(cli_run_timing_verdict PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "timing verdict test: OK")
endif()
# The eval defaults (speeds, trials, ablations, seed): --help, README and docs quote one set.
if(TARGET kestrel)
  add_test(NAME cli_eval_default_speeds COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/eval_default_speeds.sh
           $<TARGET_FILE:kestrel> ${KESTREL_ROOT})
  set_tests_properties(cli_eval_default_speeds PROPERTIES PASS_REGULAR_EXPRESSION "eval default speeds test: OK")
endif()
# The progress line of run and budget: on a pseudo-terminal only, <= 2 Hz, quiet with -q.
if(TARGET kestrel)
  add_test(NAME cli_progress COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/progress.sh $<TARGET_FILE:kestrel>
           ${KESTREL_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/progress)
  set_tests_properties(cli_progress PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "progress test: OK")
endif()
# tools/bench_compare.py: two `make bench` folders compared, exact output on tiny files.
add_test(NAME cli_bench_compare COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/bench_compare.sh ${KESTREL_ROOT}
         ${CMAKE_CURRENT_BINARY_DIR}/bench_compare)
set_tests_properties(cli_bench_compare PROPERTIES SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "bench compare test: OK")
