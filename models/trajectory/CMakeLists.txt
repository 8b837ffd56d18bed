# Trajectory readers (kestrel trajectory.csv, TUM, EuRoC) for `kestrel verify`.
kestrel_library(kestrel_trajectory SOURCES trajectory.cpp DEPS kestrel_base Eigen3::Eigen)
