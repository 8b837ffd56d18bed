if(TARGET kestrel_plugin_goal)
  kestrel_test(test_goal_plugin SOURCES ${CMAKE_CURRENT_LIST_DIR}/goal_test.cpp
               DEPS kestrel_plugin_goal kestrel_scene kestrel_messages)
endif()
