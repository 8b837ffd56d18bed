kestrel_test(ulog_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/ulog_test.cpp DEPS kestrel_ulog kestrel_trajectory)
