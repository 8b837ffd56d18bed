# Recorded depth + pose sequences (TUM RGB-D, 7-Scenes, run folders; bags through
# plugins/ros) for `kestrel replay`. PNGs through libpng, not OpenCV's imgcodecs (which
# the program must not load, tests/cli/flight.cmake).
find_package(PNG REQUIRED)
kestrel_library(kestrel_sequence SOURCES sequence.cpp
                DEPS kestrel_base kestrel_trajectory PNG::PNG Eigen3::Eigen)
