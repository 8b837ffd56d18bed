# The whole flight on 2 workers against lockstep, and two short ones (1.5 s simulated, 1 s
# of real clock) that also run under ThreadSanitizer (ctest flight_two_workers_tsan, label
# tsan).
set(KESTREL_FLIGHT_TEST_PLUGINS kestrel_camera_plugin kestrel_perception_plugin kestrel_mpc_plugin
    kestrel_dynamics_plugin kestrel_collision_monitor_plugin kestrel_logger_plugin)
set(KESTREL_FLIGHT_TEST_OK TRUE)
foreach(p ${KESTREL_FLIGHT_TEST_PLUGINS} kestrel_scene)
  if(NOT TARGET ${p})
    set(KESTREL_FLIGHT_TEST_OK FALSE)
  endif()
endforeach()
if(KESTREL_FLIGHT_TEST_OK)
  kestrel_test(flight_two_workers_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/flight_two_workers_test.cpp
               DEPS ${KESTREL_FLIGHT_TEST_PLUGINS} kestrel_scene kestrel_messages TIMEOUT 900)
  set_tests_properties(flight_two_workers_test PROPERTIES
                       ENVIRONMENT "GTEST_FILTER=-FlightTwoWorkers.AShort*")
  add_test(NAME flight_two_workers_tsan COMMAND flight_two_workers_test
           --gtest_filter=FlightTwoWorkers.AShort*)
  set_tests_properties(flight_two_workers_tsan PROPERTIES TIMEOUT 300 LABELS tsan)
  add_dependencies(kestrel_tsan_tests flight_two_workers_test)
endif()
