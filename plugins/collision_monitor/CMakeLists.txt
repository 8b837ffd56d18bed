# The `collision_monitor` plugin: FCL check of the vehicle sphere against the scene at every
# plant step (models/collision), ends the run (collision / reached / timeout).
if(TARGET kestrel_scene)
  kestrel_plugin(kestrel_collision_monitor_plugin SOURCES collision_monitor.cpp
                 DEPS kestrel_collision kestrel_scene kestrel_messages)
  kestrel_embed_text(kestrel_collision_monitor_plugin ${CMAKE_CURRENT_SOURCE_DIR}/collision_monitor.yaml
                     kestrel_collision_monitor_yaml)
else()
  message(STATUS "collision_monitor: not built (needs kestrel_scene for load_scene)")
endif()
