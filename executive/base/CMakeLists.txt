# The base layer: error, time, params, pool, prefault, json, random. Depends on nothing of
# ours (yaml-cpp, nlohmann-json, Eigen only); executive/, models/ and plugins/ all build on it.
find_package(nlohmann_json 3.10 REQUIRED)
kestrel_library(kestrel_base SOURCES params.cpp
                DEPS yaml-cpp nlohmann_json::nlohmann_json Eigen3::Eigen)
