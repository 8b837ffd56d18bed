kestrel_test(plausibility_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/plausibility_test.cpp DEPS kestrel_trajectory)
