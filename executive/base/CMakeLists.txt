# The base layer: error, time, params, pool, prefault, json, random, strict YAML, input
# limits. Depends on nothing of ours (yaml-cpp, nlohmann-json, Eigen only); executive/,
# models/ and plugins/ all build on it.
find_package(nlohmann_json 3.10 REQUIRED)
kestrel_library(kestrel_base SOURCES params.cpp strict_yaml.cpp input_limits.cpp time_format.cpp printable.cpp
                DEPS yaml-cpp nlohmann_json::nlohmann_json Eigen3::Eigen)
# Its users (plugin modules built against the installed package too) compile as C++20.
target_compile_features(kestrel_base PUBLIC cxx_std_20)

file(GLOB KESTREL_BASE_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
kestrel_install_library(kestrel_base EXPORT_NAME base HEADERS ${KESTREL_BASE_HEADERS})
