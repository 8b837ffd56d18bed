if(TARGET kestrel_goal_plugin)
  kestrel_test(goal_plugin_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/goal_plugin_test.cpp
               DEPS kestrel_goal_plugin kestrel_scene kestrel_messages)
endif()
