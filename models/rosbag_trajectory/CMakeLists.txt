# Reading a vehicle's poses from a ROS 1 bag (librosbag_storage) for `kestrel verify`.
# Optional: only with ROS 1 installed (cmake/kestrel_ros.cmake).
include(${KESTREL_ROOT}/cmake/kestrel_ros.cmake)
if(NOT KESTREL_HAVE_ROS)
  return()
endif()
kestrel_library(kestrel_rosbag_trajectory SOURCES rosbag_trajectory.cpp
                DEPS kestrel_trajectory kestrel_ros_deps)
# ROS 1 message headers need C++17 (std::allocator<void>::rebind); the header is ROS-free.
set_source_files_properties(rosbag_trajectory.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
target_compile_definitions(kestrel_rosbag_trajectory INTERFACE KESTREL_HAVE_ROSBAG=1)
