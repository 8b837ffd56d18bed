# The `dynamics` plugin: the quadrotor plant in the loop (models/quadrotor).
kestrel_plugin(kestrel_dynamics_plugin SOURCES dynamics_plugin.cpp DEPS kestrel_quadrotor kestrel_messages)
kestrel_embed_text(kestrel_dynamics_plugin ${CMAKE_CURRENT_SOURCE_DIR}/dynamics.yaml kestrel_dynamics_yaml)
