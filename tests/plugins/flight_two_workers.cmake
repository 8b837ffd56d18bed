# The whole flight on 2 workers against lockstep. Not labelled tsan: its TSan build
# (Embree, TBB, Ipopt, OpenCV uninstrumented) crashes at start-up (SIGSEGV before main).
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
endif()
