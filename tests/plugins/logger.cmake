# The logger plugin, driven by hand through Feed<T> (no scheduler).
if(TARGET kestrel_plugin_logger)
  kestrel_test(test_logger SOURCES ${CMAKE_CURRENT_LIST_DIR}/logger_test.cpp DEPS kestrel_plugin_logger)
endif()
