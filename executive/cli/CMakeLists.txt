# The `kestrel` program. Command files may need models (verify, scene, model-check);
# plugins are linked, never included.
file(GLOB KESTREL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# flight_*.cpp / eval_*.cpp and png_writer.cpp form the kestrel_eval library (flight_eval.cmake).
list(FILTER KESTREL_CLI_SOURCES EXCLUDE REGEX "/((flight|eval)_[^/]*|png_writer)\\.cpp$")
include(${CMAKE_CURRENT_SOURCE_DIR}/flight_eval.cmake)
add_executable(kestrel ${KESTREL_CLI_SOURCES})
target_compile_options(kestrel PRIVATE ${KESTREL_WARNINGS})
target_include_directories(kestrel PRIVATE ${KESTREL_ROOT})
target_include_directories(kestrel SYSTEM PRIVATE ${CLI11_INCLUDE_DIR})
get_property(plugins GLOBAL PROPERTY KESTREL_PLUGINS)
set(KESTREL_CLI_MODEL_LIBS "" CACHE INTERNAL "")
foreach(lib kestrel_point_mass kestrel_cvode_reference kestrel_quadrotor kestrel_scene kestrel_obstacle_map kestrel_verify kestrel_eval kestrel_rosbag_trajectory)
  if(TARGET ${lib})
    list(APPEND KESTREL_CLI_MODEL_LIBS ${lib})
  endif()
endforeach()
target_link_libraries(kestrel PRIVATE kestrel_executive ${KESTREL_CLI_MODEL_LIBS} ${plugins})
set_target_properties(kestrel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
