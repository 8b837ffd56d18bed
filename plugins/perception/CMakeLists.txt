# Perception (paper section IV). kestrel_perception: the depth processing as a plain
# library (tests, benchmarks); kestrel_perception_plugin: the registered "perception" task.
kestrel_library(kestrel_perception
  SOURCES depth_processor.cpp canny.cpp
  DEPS kestrel_obstacle_map kestrel_messages kestrel_opencv)
kestrel_embed_text(kestrel_perception ${CMAKE_CURRENT_SOURCE_DIR}/perception.yaml kestrel_perception_yaml)
kestrel_plugin(kestrel_perception_plugin SOURCES perception_plugin.cpp DEPS kestrel_perception)
