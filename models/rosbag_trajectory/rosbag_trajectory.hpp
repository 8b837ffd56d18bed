#pragma once
// A vehicle's poses from a ROS 1 bag, for `kestrel verify FLIGHT.bag --topic T`, read through
// librosbag_storage (no bag format of our own). The topic's type decides the reading:
//   geometry_msgs/PoseStamped       header.stamp, pose
//   nav_msgs/Odometry               header.stamp, pose.pose, twist.twist.linear (REP-105: in
//                                   child_frame_id, the body; rotated into the world here)
//   geometry_msgs/TransformStamped  header.stamp, transform (parent -> child)
// Any other type, an absent topic (the error lists the bag's topics), NaN / inf, or a stamp
// that does not increase is a ConfigError naming the bag, the topic and the message index.
// No ROS header leaks out of this one: callers build as C++20.
#include <string>

#include "models/trajectory/trajectory.hpp"

namespace kestrel::models {

Trajectory load_rosbag_trajectory(const std::string& bag_path, const std::string& topic);

}  // namespace kestrel::models
