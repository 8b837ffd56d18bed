# Trajectory readers (kestrel trajectory.csv, TUM, EuRoC, PX4 ULog) for `kestrel verify`.
kestrel_library(kestrel_trajectory SOURCES trajectory.cpp trajectory_ulog.cpp
                DEPS kestrel_base kestrel_ulog Eigen3::Eigen)
