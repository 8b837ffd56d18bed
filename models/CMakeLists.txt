# models/: the mathematics of the vehicle and the world. Depends on the base layer
# (executive/base/: params, errors, time, pools) only: no notion of tasks or schedules.
kestrel_library(kestrel_point_mass SOURCES point_mass/point_mass.cpp DEPS kestrel_base Eigen3::Eigen)
kestrel_embed_text(kestrel_point_mass ${CMAKE_CURRENT_SOURCE_DIR}/params/point_mass.yaml kestrel_point_mass_yaml)

# Each model folder adds its library here (one line per folder, keep alphabetical):
foreach(sub collision cvode_reference obstacle_map quadrotor rosbag_trajectory run_log scene sequence trajectory ulog)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
