# The base layer: error, time, params, pool, prefault, json, random. Depends on nothing of
# ours (yaml-cpp, Eigen only); executive/, models/ and plugins/ all build on it.
kestrel_library(kestrel_base SOURCES params.cpp DEPS yaml-cpp Eigen3::Eigen)
