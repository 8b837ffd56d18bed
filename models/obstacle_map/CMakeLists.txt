# The dual KD-tree obstacle map (paper section IV): perception builds it, the MPC queries
# it. nanoflann is header-only (Debian libnanoflann-dev) and part of our public interface.
kestrel_library(kestrel_obstacle_map
  SOURCES point_cloud_tree.cpp obstacle_map.cpp obstacle_map_queries.cpp
  DEPS kestrel_base Eigen3::Eigen)
target_include_directories(kestrel_obstacle_map SYSTEM PUBLIC ${NANOFLANN_INCLUDE_DIR})
# FrameCoverage::windows and KeyframeBounds::lower_bounds_sq take square roots in loops
# meant to vectorise; errno for sqrt of a negative (never the case there) would keep them
# scalar. Without -fno-trapping-math GCC turns max(x, 0)^2 into a branch (x > 0 ? x*x : 0,
# which it may not then execute unconditionally) and the bounds loop stays scalar too.
# Results are unchanged: sqrt is exact either way, only errno and the floating-point
# exception flags (which nothing reads) are not kept.
set_source_files_properties(obstacle_map.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
