# The MPC (paper section V): kestrel_mpc is the solver core (condensed NLP + Ipopt +
# planner, usable by tests and benchmarks without the executive's scheduler);
# kestrel_mpc_plugin registers the "mpc" plugin.
# The dense KKT solver Ipopt loads as HSL's MA27 (dense_ma27.hpp): a shared library whose
# file name and SONAME are libhsl.so, so that Ipopt's dlopen("libhsl.so") finds it loaded.
add_library(kestrel_dense_ma27 SHARED dense_ma27.cpp)
set_target_properties(kestrel_dense_ma27 PROPERTIES OUTPUT_NAME hsl)
target_include_directories(kestrel_dense_ma27 PUBLIC $<BUILD_INTERFACE:${KESTREL_ROOT}>)
target_compile_options(kestrel_dense_ma27 PRIVATE ${KESTREL_WARNINGS})
target_link_libraries(kestrel_dense_ma27 PRIVATE LAPACK::LAPACK Eigen3::Eigen)
kestrel_library(kestrel_mpc
  SOURCES condensed_nlp.cpp stage_hessian.cpp mpc_planner.cpp mpc_settings.cpp escape.cpp
  DEPS kestrel_point_mass kestrel_messages kestrel_executive Eigen3::Eigen PkgConfig::IPOPT
       kestrel_dense_ma27)
kestrel_embed_text(kestrel_mpc ${CMAKE_CURRENT_SOURCE_DIR}/mpc.yaml kestrel_mpc_yaml)
# Ipopt's headers are third-party: SYSTEM so their warnings are not ours.
get_target_property(_ipopt_inc PkgConfig::IPOPT INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(kestrel_mpc SYSTEM PUBLIC ${_ipopt_inc})

if(TARGET kestrel_obstacle_map)
  kestrel_plugin(kestrel_mpc_plugin SOURCES mpc_plugin.cpp DEPS kestrel_mpc kestrel_obstacle_map kestrel_scene)
else()
  message(STATUS "kestrel: kestrel_obstacle_map missing; the mpc plugin is not built")
endif()
