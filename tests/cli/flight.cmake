# True when the program links every plugin the flight schedule names.
get_property(kestrel_linked_plugins GLOBAL PROPERTY KESTREL_PLUGINS)
set(KESTREL_FLIGHT_PLUGINS_BUILT TRUE)
foreach(p camera perception mpc dynamics collision_monitor logger)
  if(NOT kestrel_linked_plugins MATCHES "${p}")
    set(KESTREL_FLIGHT_PLUGINS_BUILT FALSE)
  endif()
endforeach()
# The flight helpers of the `kestrel` program: run-folder readers and pictures.
if(TARGET kestrel_flight)
  kestrel_test(flight_pictures_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/flight_pictures_test.cpp
               DEPS kestrel_flight kestrel_opencv_imgcodecs)
endif()
if(TARGET kestrel_flight)
  kestrel_test(flight_summary_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/flight_summary_test.cpp DEPS kestrel_flight)
  kestrel_test(mcap_writer_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mcap_writer_test.cpp DEPS kestrel_flight)
endif()
# The whole flight (needs every flight plugin in the program, camera included).
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_flight_run COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/flight_run.sh ${CMAKE_BINARY_DIR}/kestrel
           ${KESTREL_ROOT}/executive/examples/forest.yaml ${CMAKE_BINARY_DIR}/test_flight)
  set_tests_properties(cli_flight_run PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "flight test: OK")
endif()
# A run's contact time and its verify's print the same digits (executive/base/time_format.hpp).
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_contact_time COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/contact_time.sh ${CMAKE_BINARY_DIR}/kestrel
           ${KESTREL_ROOT}/executive/examples/forest.yaml ${CMAKE_BINARY_DIR}/test_contact_time)
  set_tests_properties(cli_contact_time PROPERTIES TIMEOUT 120 LABELS cli)
endif()
# MCAP export of a short flight, read back with @mcap/core (npm) against the run folder.
find_program(KESTREL_NODE node)
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT AND KESTREL_NODE)
  add_test(NAME cli_export_mcap COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/export_mcap.sh ${CMAKE_BINARY_DIR}/kestrel
           ${KESTREL_ROOT}/executive/examples/forest.yaml ${KESTREL_ROOT}/tests/node/mcap_readback.mjs
           ${CMAKE_BINARY_DIR}/test_export_mcap)
  set_tests_properties(cli_export_mcap PROPERTIES TIMEOUT 120 LABELS cli SKIP_RETURN_CODE 77)
endif()
# A flight killed with SIGKILL: verify and export use its files up to the cut and say where.
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT AND KESTREL_NODE)
  add_test(NAME cli_killed_run COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/killed_run.sh ${CMAKE_BINARY_DIR}/kestrel
           ${KESTREL_ROOT}/executive/examples/forest.yaml ${KESTREL_ROOT}/tests/node/mcap_readback.mjs
           ${CMAKE_BINARY_DIR}/test_killed_run)
  set_tests_properties(cli_killed_run PROPERTIES TIMEOUT 120 LABELS cli PASS_REGULAR_EXPRESSION "killed run test: OK")
endif()
# The corridor with its moving goal (plugins/goal added by `kestrel run` for a goal_arc scene).
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT AND TARGET kestrel_goal_plugin)
  add_test(NAME cli_corridor_flight COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/corridor_flight.sh ${CMAKE_BINARY_DIR}/kestrel
           ${KESTREL_ROOT}/executive/examples/forest.yaml ${CMAKE_BINARY_DIR}/test_corridor_flight)
  set_tests_properties(cli_corridor_flight PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "corridor test: OK")
endif()
# The forward acceleration limit keeps the branch in view: canopy seed 1003 at 10 m/s,
# noisy, reached with it and a collision without it (docs/mpc.md "Keeping the view ahead").
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_view_ahead_flight COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/view_ahead_flight.sh ${CMAKE_BINARY_DIR}/kestrel
           ${KESTREL_ROOT}/executive/examples/forest.yaml ${CMAKE_BINARY_DIR}/test_view_ahead_flight)
  set_tests_properties(cli_view_ahead_flight PROPERTIES TIMEOUT 300 LABELS cli PASS_REGULAR_EXPRESSION "view ahead test: OK")
endif()
# The program must not load libopencv_imgcodecs (~115 more shared libraries at every
# start; it writes PNGs with executive/flight/png_writer.hpp, docs/build.md).
if(TARGET kestrel)
  add_test(NAME cli_kestrel_without_imgcodecs
           COMMAND sh -c "ldd \"$1\" | grep imgcodecs && exit 1; echo 'no imgcodecs: OK'" sh $<TARGET_FILE:kestrel>)
  set_tests_properties(cli_kestrel_without_imgcodecs PROPERTIES PASS_REGULAR_EXPRESSION "no imgcodecs: OK")
endif()
# The shipped flight in real time on 2 workers: no miss, trajectory identical to sim
# (skipped, exit 77, only when the host is overloaded; see the script).
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_realtime_flight COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/realtime_flight.sh
           ${CMAKE_BINARY_DIR}/kestrel ${KESTREL_ROOT}/executive/examples/forest.yaml
           ${CMAKE_BINARY_DIR}/test_realtime_flight)
  set_tests_properties(cli_realtime_flight PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE)
endif()
# Every fallback path in flight, by injected faults (tests/cli/fault_flights.sh).
if(TARGET kestrel AND TARGET kestrel_flight AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_fault_flights COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/fault_flights.sh
           ${CMAKE_BINARY_DIR}/kestrel ${KESTREL_ROOT}/executive/examples/forest.yaml
           ${CMAKE_BINARY_DIR}/test_fault_flights)
  set_tests_properties(cli_fault_flights PROPERTIES TIMEOUT 900 PASS_REGULAR_EXPRESSION "fault flights: OK")
endif()
