# The logger plugin, driven by hand through Feed<T> (no scheduler).
if(TARGET kestrel_logger_plugin)
  # Labelled tsan: the logger's writer thread drains its rings under ThreadSanitizer too.
  kestrel_test(logger_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/logger_test.cpp DEPS kestrel_logger_plugin
               LABELS tsan)
  add_dependencies(kestrel_tsan_tests logger_test)
endif()
