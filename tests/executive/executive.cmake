# The executive's tests. Suites labelled `tsan` are also built and run under
# ThreadSanitizer (make test-tsan): they depend only on kestrel_executive and compile the
# test plugins' sources in directly (the TSan build has no plugins/ folder).
set(KESTREL_EXEC_TEST_PLUGINS
  ${KESTREL_ROOT}/plugins/test_plugins/counter_source.cpp
  ${KESTREL_ROOT}/plugins/test_plugins/checksum_sink.cpp
  ${KESTREL_ROOT}/plugins/test_plugins/relay.cpp
  ${KESTREL_ROOT}/plugins/test_plugins/slow_task.cpp)

foreach(suite spsc_ring mailbox pool diagnostics scheduler_threads)
  kestrel_test(executive_${suite}_test
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/${suite}_test.cpp ${KESTREL_EXEC_TEST_PLUGINS}
    DEPS kestrel_executive LABELS tsan TIMEOUT 600)
  add_dependencies(kestrel_tsan_tests executive_${suite}_test)
endforeach()

foreach(suite channel scheduler_model schedule fault)
  kestrel_test(executive_${suite}_test
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/${suite}_test.cpp ${KESTREL_EXEC_TEST_PLUGINS}
    DEPS kestrel_executive)
endforeach()

if(TARGET kestrel_test_module)
  kestrel_test(executive_runner_test
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/runner_test.cpp ${KESTREL_EXEC_TEST_PLUGINS}
    DEPS kestrel_executive)
  target_compile_definitions(executive_runner_test PRIVATE
    KESTREL_TEST_MODULE_PATH="$<TARGET_FILE:kestrel_test_module>")
  add_dependencies(executive_runner_test kestrel_test_module)
endif()
