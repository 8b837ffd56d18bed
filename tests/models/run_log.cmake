kestrel_test(run_log_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/run_log_test.cpp DEPS kestrel_run_log)
