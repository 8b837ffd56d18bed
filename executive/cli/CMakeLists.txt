# The `kestrel` program: main.cpp and one cmd_<name>.cpp per subcommand (commands.hpp).
# Command files may need models (verify, scene, model-check) and the flight tools
# (executive/flight/); plugins are linked, never included.
add_executable(kestrel
  main.cpp cmd_run.cpp cmd_verify.cpp cmd_scene.cpp cmd_eval.cpp cmd_model_check.cpp
  cmd_budget.cpp cmd_ulog.cpp cmd_export.cpp cmd_params.cpp cmd_replay.cpp)
target_compile_options(kestrel PRIVATE ${KESTREL_WARNINGS})
target_include_directories(kestrel PRIVATE ${KESTREL_ROOT})
target_include_directories(kestrel SYSTEM PRIVATE ${CLI11_INCLUDE_DIR})
get_property(plugins GLOBAL PROPERTY KESTREL_PLUGINS)
target_link_libraries(kestrel PRIVATE kestrel_executive kestrel_flight kestrel_point_mass
  kestrel_cvode_reference kestrel_quadrotor kestrel_scene kestrel_obstacle_map kestrel_verify
  kestrel_ulog $<TARGET_NAME_IF_EXISTS:kestrel_rosbag_trajectory> ${plugins} kestrel_allocator)
set_target_properties(kestrel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
