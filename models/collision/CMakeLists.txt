# FCL geometry of a scene and the collision/clearance queries of `kestrel verify` and the
# collision monitor.
kestrel_library(kestrel_collision
  SOURCES collision_world.cpp clearance_sweep.cpp path_verification.cpp track_placement.cpp
  DEPS kestrel_base Eigen3::Eigen fcl)

# What `kestrel verify` links (executive/cli/CMakeLists.txt picks `kestrel_verify` up by
# name): the collision queries, the trajectory readers and, once it is built, the scene
# loader. The generator expressions are evaluated after every folder is configured, so the
# order of models/ subfolders does not matter.
add_library(kestrel_verify INTERFACE)
target_link_libraries(kestrel_verify INTERFACE kestrel_collision kestrel_trajectory $<TARGET_NAME_IF_EXISTS:kestrel_scene>)
target_compile_definitions(kestrel_verify INTERFACE $<$<TARGET_EXISTS:kestrel_scene>:KESTREL_HAVE_SCENE_LOADER=1>)
