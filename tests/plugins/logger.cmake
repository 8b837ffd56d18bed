# The logger plugin, driven by hand through Feed<T> (no scheduler).
if(TARGET kestrel_logger_plugin)
  kestrel_test(logger_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/logger_test.cpp DEPS kestrel_logger_plugin)
endif()
