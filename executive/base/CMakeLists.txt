# The base layer: error, time, params, pool, prefault, json, random, strict YAML, input
# limits. Depends on nothing of ours (yaml-cpp, Eigen only); executive/, models/ and
# plugins/ all build on it.
kestrel_library(kestrel_base SOURCES params.cpp strict_yaml.cpp input_limits.cpp
                DEPS yaml-cpp Eigen3::Eigen)
