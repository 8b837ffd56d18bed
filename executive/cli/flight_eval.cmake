# The flight and evaluation helpers of the `kestrel` program (flight_*.cpp, eval_*.cpp,
# png_writer.cpp): run-folder readers, pictures, summaries, the sweep runner. A library
# of their own so the tests link them without the program. Included by
# executive/cli/CMakeLists.txt after it filtered these files out of the program's sources
# and before the program is defined (its name, kestrel_eval, is in the program's link list).
# flight_run_extension.cpp holds a static registrar, so it goes into the program itself
# (a static library would let the linker drop it).
file(GLOB KESTREL_FLIGHT_EVAL_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_LIST_DIR}/flight_*.cpp ${CMAKE_CURRENT_LIST_DIR}/eval_*.cpp
     ${CMAKE_CURRENT_LIST_DIR}/png_writer.cpp)
list(FILTER KESTREL_FLIGHT_EVAL_SOURCES EXCLUDE REGEX "/flight_run_extension\\.cpp$")
if(TARGET kestrel_scene AND KESTREL_FLIGHT_EVAL_SOURCES)
  kestrel_library(kestrel_eval SOURCES ${KESTREL_FLIGHT_EVAL_SOURCES}
                  DEPS kestrel_executive kestrel_scene kestrel_opencv ZLIB::ZLIB yaml-cpp Eigen3::Eigen)
  target_compile_definitions(kestrel_eval PUBLIC KESTREL_HAS_FLIGHT_HELPERS)
  target_compile_definitions(kestrel_eval PRIVATE KESTREL_SOURCE_DIR="${KESTREL_ROOT}")
  target_include_directories(kestrel_eval SYSTEM PUBLIC ${CLI11_INCLUDE_DIR})
  if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/run_extensions.hpp)
    list(APPEND KESTREL_CLI_SOURCES ${CMAKE_CURRENT_LIST_DIR}/flight_run_extension.cpp)
  endif()
endif()
