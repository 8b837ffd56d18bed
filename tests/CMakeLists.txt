# Tests mirror the source tree. Suites labelled `tsan` are also built and run under
# ThreadSanitizer by `make test` (target kestrel_tsan_tests): the executive's concurrency
# tests and the logger (its writer thread).
add_custom_target(kestrel_tsan_tests)
foreach(sub executive models plugins cli layering style package fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    # The TSan build configures the suites that hold `tsan` tests (it builds and runs
    # only those: target kestrel_tsan_tests, ctest -L tsan).
    if(NOT KESTREL_TSAN_ONLY OR sub STREQUAL "executive" OR sub STREQUAL "plugins")
      add_subdirectory(${sub})
    endif()
  endif()
endforeach()
