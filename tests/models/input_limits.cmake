# The readers' bounds and strictness, unit by unit: strict YAML (executive/base), the mesh
# check, the iterative URDF/SDF reader, trajectory limits.
kestrel_test(input_limits_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/input_limits_test.cpp
             DEPS kestrel_scene kestrel_trajectory kestrel_collision TIMEOUT 120)
