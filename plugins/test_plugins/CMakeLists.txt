# The executive's test plugins, linked into `kestrel` so the executive can be shown and
# tested before the flight plugins exist (executive/examples/).
set(KESTREL_TEST_PLUGIN_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/counter_source.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/checksum_sink.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/relay.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/slow_task.cpp)
kestrel_plugin(kestrel_test_plugins SOURCES ${KESTREL_TEST_PLUGIN_SOURCES})

# A plugin built as a separate loadable module (dlopen by path), for the loader test.
if(BUILD_TESTING)
  add_library(kestrel_test_module MODULE module/module_source.cpp)
  target_include_directories(kestrel_test_module PRIVATE ${KESTREL_ROOT})
  target_compile_options(kestrel_test_module PRIVATE ${KESTREL_WARNINGS})
  target_link_libraries(kestrel_test_module PRIVATE kestrel_executive)
  set_target_properties(kestrel_test_module PROPERTIES PREFIX "" OUTPUT_NAME kestrel_test_module
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/plugins)
endif()
