# Trajectory readers (kestrel trajectory.csv, TUM, EuRoC, PX4 ULog) for `kestrel verify`.
kestrel_library(kestrel_trajectory SOURCES trajectory.cpp trajectory_ulog.cpp plausibility.cpp
                trajectory_export.cpp trajectory_align.cpp
                DEPS kestrel_base kestrel_ulog Eigen3::Eigen)
kestrel_embed_text(kestrel_trajectory ${CMAKE_CURRENT_SOURCE_DIR}/../params/trajectory_plausibility.yaml
                   kestrel_trajectory_plausibility_yaml)
