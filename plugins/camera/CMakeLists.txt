# The `camera` plugin: the simulated depth camera (Embree ray casting of models/scene).
kestrel_plugin(kestrel_camera_plugin
  SOURCES camera_plugin.cpp depth_renderer.cpp depth_noise.cpp
  DEPS kestrel_scene kestrel_messages embree)
kestrel_embed_text(kestrel_camera_plugin ${CMAKE_CURRENT_SOURCE_DIR}/camera.yaml kestrel_camera_yaml)
add_library(kestrel_plugin_camera ALIAS kestrel_camera_plugin)  # the name pattern of the other plugins
