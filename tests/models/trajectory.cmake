kestrel_test(trajectory_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/trajectory_test.cpp DEPS kestrel_trajectory)
