kestrel_test(perception_depth_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_depth_test.cpp
  DEPS kestrel_perception)
kestrel_test(perception_real_data_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_real_data_test.cpp
  DEPS kestrel_perception kestrel_opencv_imgcodecs)
kestrel_test(perception_plugin_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_plugin_test.cpp
  DEPS kestrel_perception_plugin kestrel_perception)
