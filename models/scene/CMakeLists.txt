# The world: scene files, procedural scenes, importers, tessellation (models/scene/*.hpp).
kestrel_library(kestrel_scene
  SOURCES scene.cpp mesh_check.cpp procedural.cpp import.cpp tessellate.cpp
  DEPS kestrel_base Eigen3::Eigen yaml-cpp assimp::assimp)
