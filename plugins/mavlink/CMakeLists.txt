# The `mavlink` plugin: a MAVLink 2 link to a PX4 (or any MAVLink) autopilot.
# kestrel_mavlink: the codec, the frame conversions and the attitude-target controller,
# a plain library (the plugin, its tests and bench_mavlink use it).
kestrel_library(kestrel_mavlink SOURCES codec.cpp frames.cpp attitude_target.cpp DEPS Eigen3::Eigen)
