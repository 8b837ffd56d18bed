# The `goal` plugin: moves the MPC's goal along the scene's arc (the corridor).
if(TARGET kestrel_scene)
  kestrel_plugin(kestrel_goal_plugin SOURCES goal_plugin.cpp DEPS kestrel_scene kestrel_point_mass kestrel_messages)
  kestrel_embed_text(kestrel_goal_plugin ${CMAKE_CURRENT_SOURCE_DIR}/goal.yaml kestrel_goal_yaml)
else()
  message(STATUS "goal: not built (needs kestrel_scene for load_scene)")
endif()
