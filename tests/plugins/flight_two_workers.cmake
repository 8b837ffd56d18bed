# The whole flight on 2 workers against lockstep (also under ThreadSanitizer: LABELS tsan).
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
               DEPS ${KESTREL_FLIGHT_TEST_PLUGINS} kestrel_scene kestrel_messages LABELS tsan TIMEOUT 900)
  add_dependencies(kestrel_tsan_tests flight_two_workers_test)
endif()
