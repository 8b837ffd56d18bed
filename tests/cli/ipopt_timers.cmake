# The MPC replaces Ipopt's CPU timers by symbol interposition (plugins/mpc/mpc_planner.cpp,
# ipopt.cpu_timers). It takes effect only while the program links libipopt as a shared
# library that calls them through its PLT: this flies one second of a forest with the
# `kestrel` program as built and fails when Ipopt did not call our timers
# (summary.json's mpc.ipopt_interposed_timer_calls is 0 or missing).
if(TARGET kestrel AND TARGET kestrel_mpc_plugin)
  set(_ipopt_dir ${CMAKE_CURRENT_BINARY_DIR}/ipopt_timers)
  add_test(NAME cli_ipopt_timers_interposed
    COMMAND sh -c "rm -rf \"$2\" && \"$1\" run \"$3\" --forest-seed 1 --speed 7 --duration 1 --no-pictures -q --out \"$2\" >/dev/null; \
      grep -E '\"ipopt_interposed_timer_calls\": [1-9][0-9]*' \"$2/summary.json\" && echo 'ipopt timers interposed: OK'"
      sh $<TARGET_FILE:kestrel> ${_ipopt_dir} ${KESTREL_ROOT}/executive/examples/forest.yaml)
  set_tests_properties(cli_ipopt_timers_interposed PROPERTIES TIMEOUT 120
    PASS_REGULAR_EXPRESSION "ipopt timers interposed: OK")
endif()
