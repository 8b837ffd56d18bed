# The binary files of a run folder (points.bin, depth.bin): their record layouts, shared by
# the writer (plugins/logger) and the readers (kestrel export, executive/flight).
kestrel_library(kestrel_run_log SOURCES run_log.cpp DEPS kestrel_base Eigen3::Eigen)
