# The executive core: clocks, channels, plugin API + loader, scheduler, schedule parser.
# Depends on the base layer (executive/base/) only.
add_subdirectory(base)
kestrel_library(kestrel_executive
  SOURCES plugin.cpp diagnostics.cpp timing.cpp scheduler.cpp schedule.cpp runner.cpp fault.cpp
          param_catalog.cpp ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
  DEPS kestrel_base yaml-cpp Eigen3::Eigen Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(kestrel_executive PRIVATE KESTREL_VERSION="${PROJECT_VERSION}")

# The commit the tree was configured from (summary.json): `git describe` and the full
# hash when configured in a checkout, "unknown" otherwise. Only build_info.cpp depends on
# it, so a new commit recompiles one file (at the next configure).
set(KESTREL_GIT_DESCRIBE "unknown")
set(KESTREL_GIT_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE describe
                  RESULT_VARIABLE describe_rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse HEAD
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE commit
                  RESULT_VARIABLE commit_rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(describe_rc EQUAL 0 AND commit_rc EQUAL 0)
    set(KESTREL_GIT_DESCRIBE "${describe}")
    set(KESTREL_GIT_COMMIT "${commit}")
  endif()
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/build_info.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)

# Installed as kestrel::executive: everything a plugin module needs (the plugin API, ports,
# channels and the test feed of testing.hpp), with the core headers of this folder only.
file(GLOB KESTREL_EXECUTIVE_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
kestrel_install_library(kestrel_executive EXPORT_NAME executive HEADERS ${KESTREL_EXECUTIVE_HEADERS})
