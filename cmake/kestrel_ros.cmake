# ROS 1 (optional): finds roscpp, librosbag_storage and the message headers, and defines
# KESTREL_HAVE_ROS and the interface target kestrel_ros_deps. Included by plugins/ros and
# models/rosbag_trajectory; the first include does the work. Without ROS it prints which
# packages are missing and the ROS parts are skipped (docs/ros.md).
include_guard(GLOBAL)
option(KESTREL_WITH_ROS "Build the ROS 1 parts when ROS 1 is installed" ON)
if(NOT KESTREL_WITH_ROS)
  message(STATUS "kestrel: KESTREL_WITH_ROS=OFF: plugins/ros, the bag reader and their tests are not built")
  set(KESTREL_HAVE_ROS OFF CACHE INTERNAL "")
  return()
endif()
pkg_check_modules(KESTREL_ROS QUIET IMPORTED_TARGET GLOBAL roscpp roscpp_serialization)
# Debian's rosbag_storage.pc requires a pluginlib.pc that no package ships: found by hand.
find_library(KESTREL_ROSBAG_STORAGE rosbag_storage)
find_library(KESTREL_CONSOLE_BRIDGE console_bridge)
find_path(KESTREL_ROSBAG_INCLUDE rosbag/bag.h)
# rosbag/bag.h includes pluginlib; Debian ships the ament one, each package's headers under
# include/<pkg>/<pkg>/.
find_path(KESTREL_PLUGINLIB_INCLUDE pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
set(KESTREL_AMENT_INCLUDES "")
foreach(pkg pluginlib class_loader rcpputils rcutils ament_index_cpp)
  if(EXISTS /usr/include/${pkg}/${pkg})
    list(APPEND KESTREL_AMENT_INCLUDES /usr/include/${pkg})
  endif()
endforeach()
find_path(KESTREL_ROS_MSGS_INCLUDE sensor_msgs/Image.h)
find_path(KESTREL_ROS_NAV_INCLUDE nav_msgs/Odometry.h)
find_path(KESTREL_ROS_VIS_INCLUDE visualization_msgs/MarkerArray.h)
# gencpp and its message definitions (std_msgs, geometry_msgs .msg files); Debian's python3
# (not a pyenv shim) is the one with genmsg.
find_program(KESTREL_ROS_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_file(KESTREL_GENCPP gen_cpp.py PATHS /usr/lib/gencpp NO_DEFAULT_PATH)
find_path(KESTREL_STD_MSGS_DIR Header.msg PATHS /usr/share/std_msgs/msg NO_DEFAULT_PATH)
find_path(KESTREL_GEOMETRY_MSGS_DIR Point.msg PATHS /usr/share/geometry_msgs/msg NO_DEFAULT_PATH)

if(NOT KESTREL_ROS_FOUND OR NOT KESTREL_ROSBAG_STORAGE OR NOT KESTREL_ROSBAG_INCLUDE OR
   NOT KESTREL_CONSOLE_BRIDGE OR NOT KESTREL_PLUGINLIB_INCLUDE OR NOT KESTREL_ROS_MSGS_INCLUDE OR NOT KESTREL_ROS_NAV_INCLUDE OR
   NOT KESTREL_ROS_VIS_INCLUDE OR NOT KESTREL_ROS_PYTHON OR NOT KESTREL_GENCPP OR
   NOT KESTREL_STD_MSGS_DIR OR NOT KESTREL_GEOMETRY_MSGS_DIR)
  message(STATUS "kestrel: ROS 1 not found (libroscpp-dev, librosbag-storage-dev, the *-msgs-dev "
                 "packages, ros-std-msgs, ros-geometry-msgs, python3-gencpp): plugins/ros, the bag "
                 "reader and their tests are not built (`make deps` installs them)")
  set(KESTREL_HAVE_ROS OFF CACHE INTERNAL "")
  return()
endif()
set(KESTREL_HAVE_ROS ON CACHE INTERNAL "")
message(STATUS "kestrel: ROS 1 found: building plugins/ros and the bag reader")
# kestrel_ros_deps: what a target that includes ROS 1 headers links.
add_library(kestrel_ros_deps INTERFACE)
target_include_directories(kestrel_ros_deps SYSTEM INTERFACE ${KESTREL_AMENT_INCLUDES})
target_link_libraries(kestrel_ros_deps INTERFACE PkgConfig::KESTREL_ROS ${KESTREL_ROSBAG_STORAGE}
                      ${KESTREL_CONSOLE_BRIDGE})

