# Helpers shared by every folder's CMakeLists.txt.

# kestrel_library(name SOURCES ... DEPS ...): a static library of ours. Its include root is
# the source tree; an installed copy's is include/kestrel (kestrel_install_library).
function(kestrel_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${KESTREL_ROOT}>)
  target_compile_options(${name} PRIVATE ${KESTREL_WARNINGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# kestrel_install_library(target EXPORT_NAME name HEADERS ...): installs a library of ours
# into the `kestrel` CMake package as kestrel::<name>, each header at its path under the
# source root below include/kestrel/ (so #include "executive/plugin.hpp" reads the same in
# and out of the tree).
function(kestrel_install_library target)
  cmake_parse_arguments(ARG "" "EXPORT_NAME" "HEADERS" ${ARGN})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARG_EXPORT_NAME})
  install(TARGETS ${target} EXPORT kestrelTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${KESTREL_INSTALL_INCLUDEDIR})
  foreach(header ${ARG_HEADERS})
    get_filename_component(dir ${header} DIRECTORY)
    file(RELATIVE_PATH dir ${KESTREL_ROOT} ${dir})
    install(FILES ${header} DESTINATION ${KESTREL_INSTALL_INCLUDEDIR}/${dir})
  endforeach()
endfunction()

# kestrel_plugin(name SOURCES ... DEPS ...): a built-in plugin as an OBJECT library, so
# its static registrar is never dropped by the linker. Link it with
# target_link_libraries(x PRIVATE name) — object files are linked whole.
function(kestrel_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} OBJECT ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${KESTREL_ROOT})
  target_compile_options(${name} PRIVATE ${KESTREL_WARNINGS})
  target_link_libraries(${name} PUBLIC kestrel_executive ${ARG_DEPS})
  set_property(GLOBAL APPEND PROPERTY KESTREL_PLUGINS ${name})
endfunction()

# kestrel_test(name SOURCES ... DEPS ... [LABELS ...]): a GoogleTest executable run by ctest.
function(kestrel_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${KESTREL_WARNINGS})
  target_include_directories(${name} PRIVATE ${KESTREL_ROOT})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE KESTREL_DATA_DIR="${KESTREL_DATA_DIR}"
                             KESTREL_SOURCE_DIR="${KESTREL_ROOT}" KESTREL_BINARY_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()

# kestrel_embed_text(target file symbol): compiles the text of `file` (e.g. a parameter
# file with the paper's defaults) into `target` as `extern const char symbol[]`, so a
# binary carries its defaults and still reads them from the YAML file in the repo.
function(kestrel_embed_text target file symbol)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${symbol}.cpp)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DIN=${file} -DOUT=${out} -DSYMBOL=${symbol} -P ${KESTREL_ROOT}/cmake/embed_text.cmake
    DEPENDS ${file} ${KESTREL_ROOT}/cmake/embed_text.cmake VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()
