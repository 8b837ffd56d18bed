if(TARGET kestrel_collision_monitor_plugin)
  kestrel_test(collision_monitor_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/collision_monitor_test.cpp
               DEPS kestrel_collision_monitor_plugin kestrel_collision kestrel_scene kestrel_messages)
endif()
