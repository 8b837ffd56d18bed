if(TARGET kestrel_plugin_collision_monitor)
  kestrel_test(collision_monitor_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/collision_monitor_test.cpp
               DEPS kestrel_plugin_collision_monitor kestrel_collision kestrel_scene kestrel_messages)
endif()
