# The `mavlink` plugin: a MAVLink 2 link to a PX4 (or any MAVLink) autopilot.
# kestrel_mavlink: the codec, the frame conversions, the attitude-target controller and the
# loopback autopilot, a plain library (the plugin, its tests and bench_mavlink use it).
kestrel_library(kestrel_mavlink SOURCES codec.cpp frames.cpp attitude_target.cpp loopback.cpp
                DEPS Eigen3::Eigen)
# The link task: transport, I/O thread, safety checks (link_plugin.hpp).
kestrel_plugin(kestrel_mavlink_plugin SOURCES link_core.cpp link_plugin.cpp transport.cpp
               DEPS kestrel_mavlink kestrel_messages kestrel_scene Threads::Threads)
kestrel_embed_text(kestrel_mavlink_plugin ${CMAKE_CURRENT_SOURCE_DIR}/mavlink.yaml kestrel_mavlink_yaml)
