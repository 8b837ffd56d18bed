kestrel_test(obstacle_map_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/obstacle_map_test.cpp
  DEPS kestrel_obstacle_map)
