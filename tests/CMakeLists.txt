# Tests mirror the source tree. Suites labelled `tsan` are also built and run under
# ThreadSanitizer by `make test` (target kestrel_tsan_tests).
add_custom_target(kestrel_tsan_tests)
foreach(sub executive models plugins cli layering style package fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    if(NOT KESTREL_TSAN_ONLY OR sub STREQUAL "executive")
      add_subdirectory(${sub})
    endif()
  endif()
endforeach()
