kestrel_test(perception_depth_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_depth_test.cpp
  DEPS kestrel_perception)
