#include "models/rosbag_trajectory/rosbag_trajectory.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <set>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {

std::int64_t to_ns(const ros::Time& t) {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000LL + static_cast<std::int64_t>(t.nsec);
}

Eigen::Quaterniond to_quat(const geometry_msgs::Quaternion& q) { return {q.w, q.x, q.y, q.z}; }

}  // namespace

Trajectory load_rosbag_trajectory(const std::string& bag_path, const std::string& topic) {
  Trajectory t;
  t.path = bag_path + " (" + topic + ")";
  try {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    rosbag::View view(bag, rosbag::TopicQuery(topic));
    if (view.size() == 0) {
      rosbag::View all(bag);
      std::set<std::string> topics;
      for (const rosbag::ConnectionInfo* c : all.getConnections())
        topics.insert(c->topic + " (" + c->datatype + ")");
      std::string list;
      for (const std::string& s : topics) list += (list.empty() ? "" : ", ") + s;
      throw ConfigError(bag_path + ": no messages on topic '" + topic +
                        "' (the bag has: " + (list.empty() ? std::string("nothing") : list) + ")");
    }
    std::size_t index = 0;
    for (const rosbag::MessageInstance& m : view) {
      const std::string& type = m.getDataType();
      TrajectorySample s;
      Eigen::Vector3d v_body = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
      if (type == "geometry_msgs/PoseStamped") {
        const auto p = m.instantiate<geometry_msgs::PoseStamped>();
        s.t_ns = to_ns(p->header.stamp);
        s.position_m = {p->pose.position.x, p->pose.position.y, p->pose.position.z};
        s.orientation = to_quat(p->pose.orientation);
      } else if (type == "nav_msgs/Odometry") {
        const auto o = m.instantiate<nav_msgs::Odometry>();
        s.t_ns = to_ns(o->header.stamp);
        s.position_m = {o->pose.pose.position.x, o->pose.pose.position.y, o->pose.pose.position.z};
        s.orientation = to_quat(o->pose.pose.orientation);
        v_body = {o->twist.twist.linear.x, o->twist.twist.linear.y, o->twist.twist.linear.z};
      } else if (type == "geometry_msgs/TransformStamped") {
        const auto f = m.instantiate<geometry_msgs::TransformStamped>();
        s.t_ns = to_ns(f->header.stamp);
        s.position_m = {f->transform.translation.x, f->transform.translation.y,
                        f->transform.translation.z};
        s.orientation = to_quat(f->transform.rotation);
      } else {
        throw ConfigError(bag_path + ": topic '" + topic + "' is " + type +
                          ", not geometry_msgs/PoseStamped, nav_msgs/Odometry or "
                          "geometry_msgs/TransformStamped");
      }
      const std::string where =
          bag_path + ": topic '" + topic + "' message " + std::to_string(index);
      if (!s.position_m.allFinite() || !s.orientation.coeffs().allFinite() ||
          s.orientation.norm() < 0.5)
        throw ConfigError(where + ": NaN / inf or a zero quaternion in the pose");
      s.orientation.normalize();
      if (v_body.allFinite()) {
        s.velocity_mps = s.orientation * v_body;
        t.has_velocity = true;
      } else if (type == "nav_msgs/Odometry") {
        throw ConfigError(where + ": NaN / inf in the twist");
      }
      if (!t.samples.empty() && s.t_ns <= t.samples.back().t_ns)
        throw ConfigError(where + ": stamp " + std::to_string(1e-9 * static_cast<double>(s.t_ns)) +
                          " s does not increase (the previous one is " +
                          std::to_string(1e-9 * static_cast<double>(t.samples.back().t_ns)) +
                          " s)");
      t.samples.push_back(s);
      ++index;
    }
  } catch (const rosbag::BagException& e) {
    throw ConfigError(bag_path + ": not a readable ROS bag (" + e.what() + ")");
  }
  t.has_orientation = true;
  return t;
}

}  // namespace kestrel::models
