# The `camera` plugin: the simulated depth camera (Embree ray casting of models/scene).
kestrel_plugin(kestrel_camera_plugin
  SOURCES camera_plugin.cpp depth_renderer.cpp depth_noise.cpp
  DEPS kestrel_scene kestrel_messages embree)
kestrel_embed_text(kestrel_camera_plugin ${CMAKE_CURRENT_SOURCE_DIR}/camera.yaml kestrel_camera_yaml)
# The per-pixel loops (ray setup, noise) are written to vectorise; -O3 lets GCC 12 do it
# (its -O2 cost model mostly declines), -fno-trapping-math lets it turn the selects into
# blends (we never read floating-point exception flags).
set_source_files_properties(depth_renderer.cpp depth_noise.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math;-ffp-contract=off")
