# The whole flight on 2 workers against lockstep (flight_two_workers_test, 27 s of sim
# time: too long for TSan), and a 1.5 s one labelled tsan (flight_tsan_test): under
# ThreadSanitizer every channel, pool handle and logger ring crosses threads.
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
  kestrel_test(flight_tsan_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/flight_tsan_test.cpp
               DEPS ${KESTREL_FLIGHT_TEST_PLUGINS} kestrel_scene kestrel_messages TIMEOUT 300
               LABELS tsan)
  add_dependencies(kestrel_tsan_tests flight_tsan_test)
endif()
