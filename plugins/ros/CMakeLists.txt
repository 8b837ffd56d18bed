# The `ros` plugin (ROS 1 node inside the executive) and the tool that writes test bags.
# Optional: built only when the ROS 1 development packages are installed (`make deps`
# installs them; docs/ros.md). Without them the rest of Kestrel builds unchanged.
include(${KESTREL_ROOT}/cmake/kestrel_ros.cmake)
if(NOT KESTREL_HAVE_ROS)
  return()
endif()

# mavros_msgs/PositionTarget, generated from plugins/ros/msg/PositionTarget.msg (MAVROS's
# definition) by gencpp at build time; tests/plugins/ros_position_target_test.cpp checks its
# md5sum against MAVROS's.
set(KESTREL_ROS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(position_target_h ${KESTREL_ROS_GEN_DIR}/mavros_msgs/PositionTarget.h)
add_custom_command(OUTPUT ${position_target_h}
  COMMAND ${KESTREL_ROS_PYTHON} ${KESTREL_GENCPP} ${CMAKE_CURRENT_SOURCE_DIR}/msg/PositionTarget.msg
          -p mavros_msgs -o ${KESTREL_ROS_GEN_DIR}/mavros_msgs -e /usr/share/gencpp
          -Imavros_msgs:${CMAKE_CURRENT_SOURCE_DIR}/msg -Istd_msgs:${KESTREL_STD_MSGS_DIR}
          -Igeometry_msgs:${KESTREL_GEOMETRY_MSGS_DIR}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/msg/PositionTarget.msg
  COMMENT "gencpp: mavros_msgs/PositionTarget" VERBATIM)
add_custom_target(kestrel_ros_msgs DEPENDS ${position_target_h})
add_library(kestrel_ros_msgs_cpp INTERFACE)
target_include_directories(kestrel_ros_msgs_cpp SYSTEM INTERFACE ${KESTREL_ROS_GEN_DIR})
target_link_libraries(kestrel_ros_msgs_cpp INTERFACE kestrel_ros_deps)
add_dependencies(kestrel_ros_msgs_cpp kestrel_ros_msgs)

kestrel_plugin(kestrel_ros_plugin
  SOURCES ros_plugin.cpp ros_link.cpp ros_types.cpp bag_sequence.cpp
  DEPS kestrel_messages kestrel_obstacle_map kestrel_ros_msgs_cpp kestrel_sequence
       kestrel_rosbag_trajectory)
kestrel_embed_text(kestrel_ros_plugin ${CMAKE_CURRENT_SOURCE_DIR}/ros.yaml kestrel_ros_yaml)

# kestrel_tum_to_bag: writes a TUM RGB-D / 7-Scenes sequence as a ROS bag (librosbag_storage)
# for the loopback tests; the data is read at test time, the bag goes to the test's temp dir.
add_executable(kestrel_tum_to_bag tum_to_bag.cpp)
target_compile_options(kestrel_tum_to_bag PRIVATE ${KESTREL_WARNINGS})
target_include_directories(kestrel_tum_to_bag PRIVATE ${KESTREL_ROOT})
target_link_libraries(kestrel_tum_to_bag PRIVATE kestrel_ros_deps kestrel_opencv_imgcodecs Eigen3::Eigen)
set_target_properties(kestrel_tum_to_bag PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# ROS 1's generated messages use std::allocator<void>::rebind, gone in C++20: the files
# that include ROS headers (ros_link.cpp, bag_sequence.cpp) are compiled as C++17 (they include
# only C++17-clean headers of ours; ros_link.hpp keeps every ROS type out of its interface).
set_source_files_properties(ros_link.cpp bag_sequence.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
set_target_properties(kestrel_tum_to_bag PROPERTIES CXX_STANDARD 17)
