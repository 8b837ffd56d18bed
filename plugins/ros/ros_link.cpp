#include "plugins/ros/ros_link.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <mavros_msgs/PositionTarget.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <time.h>
#include <visualization_msgs/MarkerArray.h>

#include <array>
#include <cmath>
#include <cstring>

#include "executive/base/error.hpp"

namespace kestrel::ros {
namespace {

std::int64_t stamp_ns(const ::ros::Time& t) {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000LL + static_cast<std::int64_t>(t.nsec);
}

Eigen::Vector3d vec(const geometry_msgs::Point& p) { return {p.x, p.y, p.z}; }
Eigen::Vector3d vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
Eigen::Quaterniond quat(const geometry_msgs::Quaternion& q) { return {q.w, q.x, q.y, q.z}; }

bool frame_ok(const std::string& expected, const std::string& got) {
  return expected.empty() || expected == got;
}

constexpr std::size_t kOdometryHistory = 256;  // 2.5 s at MAVROS's 100 Hz

}  // namespace

struct RosLink::Node {
  explicit Node(RosLink& link) : owner(link) {}
  RosLink& owner;
  ::ros::CallbackQueue queue;
  std::unique_ptr<::ros::NodeHandle> nh;
  ::ros::Subscriber depth_sub, info_sub, odom_sub, pose_sub, twist_sub;
  ::ros::Publisher setpoint_pub, path_pub, markers_pub;

  // ROS-thread state.
  bool have_info = false;
  CameraIntrinsics info;
  std::array<OdometrySample, kOdometryHistory> history{};
  std::size_t history_count = 0, history_next = 0;
  bool have_twist = false;
  Eigen::Vector3d twist_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d twist_angular = Eigen::Vector3d::Zero();
  std::uint32_t setpoint_seq = 0;
  std::int64_t last_markers_mono_ns = 0;
  nav_msgs::Path path;
  visualization_msgs::MarkerArray markers;
  mavros_msgs::PositionTarget target;
  std::unique_ptr<rosbag::Bag> bag;  // record_bag; written on the ROS thread only

  template <typename M>
  void record(const std::string& topic, const M& m) {
    if (!bag) return;
    bag->write(topic, ::ros::Time::now(), m);
    ++messages_recorded;
  }

  std::atomic<std::int64_t> odometry_received{0}, odometry_nonfinite{0}, odometry_wrong_frame{0},
      odometry_no_twist{0}, depth_received{0}, depth_bad_encoding{0}, depth_too_large{0},
      depth_wrong_frame{0}, depth_no_camera_info{0}, depth_intrinsics_mismatch{0}, depth_no_pose{0},
      depth_buffers_full{0}, camera_info_nonfinite{0}, setpoints_published{0}, paths_published{0},
      markers_published{0}, messages_recorded{0};

  void accept_odometry(const OdometrySample& s) {
    if (!s.finite()) {
      ++odometry_nonfinite;
      ROS_WARN_THROTTLE(1.0, "kestrel: odometry with NaN/inf dropped (%lld so far)",
                        static_cast<long long>(odometry_nonfinite.load()));
      return;
    }
    OdometrySample n = s;
    n.orientation.normalize();
    history[history_next] = n;
    history_next = (history_next + 1) % kOdometryHistory;
    if (history_count < kOdometryHistory) ++history_count;
    owner.odometry_box_.write(n);
  }

  void on_odometry(const nav_msgs::Odometry::ConstPtr& m) {
    ++odometry_received;
    record(owner.config_.odometry_topic, *m);
    const RosLinkConfig& c = owner.config_;
    if (!frame_ok(c.world_frame_id, m->header.frame_id) ||
        !frame_ok(c.body_frame_id, m->child_frame_id)) {
      ++odometry_wrong_frame;
      ROS_WARN_THROTTLE(1.0, "kestrel: odometry in frame '%s'/'%s', expected '%s'/'%s': dropped",
                        m->header.frame_id.c_str(), m->child_frame_id.c_str(),
                        c.world_frame_id.c_str(), c.body_frame_id.c_str());
      return;
    }
    OdometrySample s;
    s.received_mono_ns = RosLink::monotonic_ns();
    s.stamp_ns = stamp_ns(m->header.stamp);
    s.position_m = vec(m->pose.pose.position);
    s.orientation = quat(m->pose.pose.orientation);
    const Eigen::Vector3d v = vec(m->twist.twist.linear);
    // REP-105: Odometry's twist is in child_frame_id (the body); Kestrel's velocity is world.
    s.velocity_mps = c.odometry_twist_in_body ? (s.orientation.normalized() * v) : v;
    s.angular_velocity_radps = vec(m->twist.twist.angular);
    accept_odometry(s);
  }

  void on_twist(const geometry_msgs::TwistStamped::ConstPtr& m) {
    record(owner.config_.twist_topic, *m);
    twist_velocity = vec(m->twist.linear);  // world (MAVROS velocity_local)
    twist_angular = vec(m->twist.angular);
    have_twist = true;
  }

  void on_pose(const geometry_msgs::PoseStamped::ConstPtr& m) {
    ++odometry_received;
    record(owner.config_.pose_topic, *m);
    if (!frame_ok(owner.config_.world_frame_id, m->header.frame_id)) {
      ++odometry_wrong_frame;
      return;
    }
    if (!have_twist) {
      ++odometry_no_twist;
      return;
    }
    OdometrySample s;
    s.received_mono_ns = RosLink::monotonic_ns();
    s.stamp_ns = stamp_ns(m->header.stamp);
    s.position_m = vec(m->pose.position);
    s.orientation = quat(m->pose.orientation);
    s.velocity_mps = twist_velocity;
    s.angular_velocity_radps = twist_angular;
    accept_odometry(s);
  }

  void on_camera_info(const sensor_msgs::CameraInfo::ConstPtr& m) {
    record(owner.config_.camera_info_topic, *m);
    CameraIntrinsics k;
    k.width_px = static_cast<int>(m->width);
    k.height_px = static_cast<int>(m->height);
    k.fx_px = m->K[0];
    k.fy_px = m->K[4];
    k.cx_px = m->K[2];
    k.cy_px = m->K[5];
    if (!k.finite()) {
      ++camera_info_nonfinite;
      return;
    }
    info = k;
    have_info = true;
  }

  const OdometrySample* nearest_pose(std::int64_t stamp) const {
    const OdometrySample* best = nullptr;
    std::int64_t best_dt = 0;
    for (std::size_t i = 0; i < history_count; ++i) {
      const std::int64_t dt = std::llabs(history[i].stamp_ns - stamp);
      if (best == nullptr || dt < best_dt) {
        best = &history[i];
        best_dt = dt;
      }
    }
    return best != nullptr && best_dt <= owner.config_.pose_match_ns ? best : nullptr;
  }

  void on_depth(const sensor_msgs::Image::ConstPtr& m) {
    ++depth_received;
    record(owner.config_.depth_topic, *m);
    const RosLinkConfig& c = owner.config_;
    msg::DepthEncoding encoding;
    double scale_m = 1.0;
    if (!depth_encoding_of(m->encoding, &encoding, &scale_m) || m->is_bigendian) {
      ++depth_bad_encoding;
      ROS_WARN_THROTTLE(1.0,
                        "kestrel: depth encoding '%s' (big endian %d) not 16UC1/32FC1: dropped",
                        m->encoding.c_str(), static_cast<int>(m->is_bigendian));
      return;
    }
    const int w = static_cast<int>(m->width), h = static_cast<int>(m->height);
    const std::size_t pixel = encoding == msg::DepthEncoding::kU16 ? 2 : 4;
    if (w <= 0 || h <= 0 || w > c.max_image_width_px || h > c.max_image_height_px ||
        m->step < w * pixel || m->data.size() < static_cast<std::size_t>(m->step) * h) {
      ++depth_too_large;
      return;
    }
    if (!frame_ok(c.camera_frame_id, m->header.frame_id)) {
      ++depth_wrong_frame;
      return;
    }
    if (!have_info) {
      ++depth_no_camera_info;
      ROS_WARN_THROTTLE(1.0, "kestrel: depth image before any CameraInfo on %s: dropped",
                        c.camera_info_topic.c_str());
      return;
    }
    if (info.width_px != w || info.height_px != h ||
        !info.matches(c.expected, c.intrinsics_tolerance_px)) {
      ++depth_intrinsics_mismatch;
      ROS_WARN_THROTTLE(
          1.0,
          "kestrel: CameraInfo %dx%d fx %.2f fy %.2f cx %.2f cy %.2f differs from the "
          "configured %dx%d fx %.2f fy %.2f cx %.2f cy %.2f: depth dropped",
          info.width_px, info.height_px, info.fx_px, info.fy_px, info.cx_px, info.cy_px,
          c.expected.width_px, c.expected.height_px, c.expected.fx_px, c.expected.fy_px,
          c.expected.cx_px, c.expected.cy_px);
      return;
    }
    const std::int64_t stamp = stamp_ns(m->header.stamp);
    const OdometrySample* pose = nearest_pose(stamp);
    if (pose == nullptr) {
      ++depth_no_pose;
      return;
    }
    int index = -1;
    if (!owner.depth_free_.try_pop(index)) {
      ++depth_buffers_full;
      return;
    }
    DepthBuffer& b = owner.depth_buffers_[static_cast<std::size_t>(index)];
    b.received_mono_ns = RosLink::monotonic_ns();
    b.stamp_ns = stamp;
    b.width = w;
    b.height = h;
    b.encoding = encoding;
    b.scale_m = scale_m;
    b.intrinsics = info;
    b.pose = *pose;
    const std::size_t row = static_cast<std::size_t>(w) * pixel;
    b.bytes.resize(row * static_cast<std::size_t>(h));  // within the reserved capacity
    for (int y = 0; y < h; ++y)
      std::memcpy(b.bytes.data() + row * static_cast<std::size_t>(y),
                  m->data.data() + static_cast<std::size_t>(m->step) * static_cast<std::size_t>(y),
                  row);
    owner.depth_filled_.try_push(index);  // cannot fail: as many slots as buffers
  }

  void publish_setpoint(const Setpoint& s) {
    target.header.seq = setpoint_seq++;
    target.header.stamp = ::ros::Time::now();
    target.header.frame_id = owner.config_.world_frame_id;
    target.coordinate_frame = kFrameLocalNed;  // MAVROS: ENU in, NED to PX4
    target.type_mask = s.type_mask;
    target.position.x = s.position_m.x();
    target.position.y = s.position_m.y();
    target.position.z = s.position_m.z();
    target.velocity.x = s.velocity_mps.x();
    target.velocity.y = s.velocity_mps.y();
    target.velocity.z = s.velocity_mps.z();
    target.acceleration_or_force.x = s.acceleration_mps2.x();
    target.acceleration_or_force.y = s.acceleration_mps2.y();
    target.acceleration_or_force.z = s.acceleration_mps2.z();
    target.yaw = static_cast<float>(s.yaw_rad);
    target.yaw_rate = 0.0f;
    setpoint_pub.publish(target);
    record(owner.config_.setpoint_topic, target);
    ++setpoints_published;
  }

  void publish_path(const msg::PredictedHorizon& h) {
    path.header.stamp = ::ros::Time::now();
    path.header.frame_id = owner.config_.world_frame_id;
    const int n = std::min(h.steps, msg::kMaxHorizon) + 1;
    path.poses.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      geometry_msgs::PoseStamped& p = path.poses[static_cast<std::size_t>(i)];
      p.header = path.header;
      p.pose.position.x = h.position_m[i].x();
      p.pose.position.y = h.position_m[i].y();
      p.pose.position.z = h.position_m[i].z();
      p.pose.orientation.w = 1.0;
    }
    path_pub.publish(path);
    record(owner.config_.path_topic, path);
    ++paths_published;
  }

  void publish_markers(const Visualisation& v) {
    const ::ros::Time now = ::ros::Time::now();
    markers.markers.resize(3);
    const char* names[2] = {"obstacles", "edges"};
    const int begin[2] = {0, v.obstacle_points};
    const int count[2] = {v.obstacle_points, v.edge_points};
    for (int k = 0; k < 2; ++k) {
      visualization_msgs::Marker& m = markers.markers[static_cast<std::size_t>(k)];
      m.header.stamp = now;
      m.header.frame_id = owner.config_.world_frame_id;
      m.ns = names[k];
      m.id = k;
      m.type = visualization_msgs::Marker::POINTS;
      m.action = visualization_msgs::Marker::ADD;
      m.pose.orientation.w = 1.0;
      m.scale.x = m.scale.y = 0.03;
      m.color.a = 1.0;
      m.color.r = k == 0 ? 1.0f : 0.2f;
      m.color.g = k == 0 ? 0.3f : 0.8f;
      m.color.b = k == 0 ? 0.1f : 1.0f;
      m.points.resize(static_cast<std::size_t>(count[k]));
      for (int i = 0; i < count[k]; ++i) {
        const Eigen::Vector3f& p = v.points[static_cast<std::size_t>(begin[k] + i)];
        m.points[static_cast<std::size_t>(i)].x = p.x();
        m.points[static_cast<std::size_t>(i)].y = p.y();
        m.points[static_cast<std::size_t>(i)].z = p.z();
      }
    }
    visualization_msgs::Marker& s = markers.markers[2];
    s.header.stamp = now;
    s.header.frame_id = owner.config_.world_frame_id;
    s.ns = "vehicle";
    s.id = 2;
    s.type = visualization_msgs::Marker::SPHERE;
    s.action = visualization_msgs::Marker::ADD;
    s.pose.position.x = v.vehicle_m.x();
    s.pose.position.y = v.vehicle_m.y();
    s.pose.position.z = v.vehicle_m.z();
    s.pose.orientation.w = 1.0;
    s.scale.x = s.scale.y = s.scale.z = 2.0 * owner.config_.vehicle_radius_m;
    s.color.a = 0.8f;
    s.color.g = 1.0f;
    markers_pub.publish(markers);
    record(owner.config_.markers_topic, markers);
    ++markers_published;
  }
};

std::int64_t RosLink::monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

RosLink::RosLink(const RosLinkConfig& config)
    : config_(config),
      depth_filled_(static_cast<std::size_t>(config.image_buffers)),
      depth_free_(static_cast<std::size_t>(config.image_buffers)),
      setpoints_(static_cast<std::size_t>(config.publish_queue)) {
  if (!::ros::isInitialized()) {
    ::ros::M_string remappings;
    ::ros::init(remappings, config_.node_name,
                ::ros::init_options::NoSigintHandler | ::ros::init_options::NoRosout);
  }
  if (!::ros::master::check())
    throw ConfigError("ros: no ROS master at " + ::ros::master::getURI() +
                      " (ROS_MASTER_URI): start roscore / rosmaster first");
  const std::size_t max_bytes = static_cast<std::size_t>(config_.max_image_width_px) *
                                static_cast<std::size_t>(config_.max_image_height_px) * 4;
  depth_buffers_.resize(static_cast<std::size_t>(config_.image_buffers));
  for (int i = 0; i < config_.image_buffers; ++i) {
    depth_buffers_[static_cast<std::size_t>(i)].bytes.reserve(max_bytes);
    depth_free_.try_push(i);
  }

  node_ = std::make_unique<Node>(*this);
  Node& n = *node_;
  n.markers.markers.reserve(3);
  n.nh = std::make_unique<::ros::NodeHandle>();
  n.nh->setCallbackQueue(&n.queue);
  const auto hints = ::ros::TransportHints().tcpNoDelay();
  n.depth_sub = n.nh->subscribe(config_.depth_topic, 2, &Node::on_depth, &n, hints);
  n.info_sub = n.nh->subscribe(config_.camera_info_topic, 2, &Node::on_camera_info, &n, hints);
  if (config_.odometry_source == "odometry") {
    n.odom_sub = n.nh->subscribe(config_.odometry_topic, 20, &Node::on_odometry, &n, hints);
  } else {
    n.pose_sub = n.nh->subscribe(config_.pose_topic, 20, &Node::on_pose, &n, hints);
    n.twist_sub = n.nh->subscribe(config_.twist_topic, 20, &Node::on_twist, &n, hints);
  }
  n.setpoint_pub = n.nh->advertise<mavros_msgs::PositionTarget>(config_.setpoint_topic, 10);
  n.path_pub = n.nh->advertise<nav_msgs::Path>(config_.path_topic, 2);
  n.markers_pub = n.nh->advertise<visualization_msgs::MarkerArray>(config_.markers_topic, 2);
  if (!config_.record_bag.empty()) {
    try {
      n.bag = std::make_unique<rosbag::Bag>(config_.record_bag, rosbag::bagmode::Write);
    } catch (const rosbag::BagException& e) {
      throw ConfigError("ros: record_bag: cannot write " + config_.record_bag + " (" + e.what() +
                        ")");
    }
  }
}

RosLink::~RosLink() { stop(); }

void RosLink::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void RosLink::stop() {
  if (running_.exchange(false) && thread_.joinable()) thread_.join();
  if (node_) {
    publish_pending();  // the last setpoints of the run still go out
    node_->depth_sub.shutdown();
    node_->info_sub.shutdown();
    node_->odom_sub.shutdown();
    node_->pose_sub.shutdown();
    node_->twist_sub.shutdown();
    if (node_->bag) {
      node_->bag->close();
      node_->bag.reset();
    }
  }
}

void RosLink::run() {
  while (running_.load(std::memory_order_relaxed) && ::ros::ok()) {
    node_->queue.callAvailable(::ros::WallDuration(0.002));
    publish_pending();
  }
}

void RosLink::publish_pending() {
  Node& n = *node_;
  Setpoint s;
  while (setpoints_.try_pop(s)) n.publish_setpoint(s);
  if (horizon_box_.refresh())
    if (const msg::PredictedHorizon* h = horizon_box_.front()) n.publish_path(*h);
  const std::int64_t now = monotonic_ns();
  const double period_ns = 1e9 / config_.markers_rate_hz;
  if (static_cast<double>(now - n.last_markers_mono_ns) >= period_ns && visual_box_.refresh()) {
    if (const Visualisation* v = visual_box_.front()) n.publish_markers(*v);
    n.last_markers_mono_ns = now;
  }
}

const OdometrySample* RosLink::odometry(bool* fresh) {
  *fresh = odometry_box_.refresh();
  return odometry_box_.front();
}

const DepthBuffer* RosLink::take_depth() {
  int index = -1, newest = -1;
  while (depth_filled_.try_pop(index)) {
    if (newest >= 0) {
      depth_free_.try_push(newest);
      ++depth_superseded_;
    }
    newest = index;
  }
  return newest >= 0 ? &depth_buffers_[static_cast<std::size_t>(newest)] : nullptr;
}

void RosLink::release_depth(const DepthBuffer* buffer) {
  depth_free_.try_push(static_cast<int>(buffer - depth_buffers_.data()));
}

bool RosLink::post_setpoint(const Setpoint& setpoint) {
  if (setpoints_.try_push(setpoint)) return true;
  ++setpoint_queue_full_;
  return false;
}

RosLinkCounters RosLink::counters() const {
  RosLinkCounters c;
  if (!node_) return c;
  const Node& n = *node_;
  c.odometry_received = n.odometry_received;
  c.odometry_nonfinite = n.odometry_nonfinite;
  c.odometry_wrong_frame = n.odometry_wrong_frame;
  c.odometry_no_twist = n.odometry_no_twist;
  c.depth_received = n.depth_received;
  c.depth_bad_encoding = n.depth_bad_encoding;
  c.depth_too_large = n.depth_too_large;
  c.depth_wrong_frame = n.depth_wrong_frame;
  c.depth_no_camera_info = n.depth_no_camera_info;
  c.depth_intrinsics_mismatch = n.depth_intrinsics_mismatch;
  c.depth_no_pose = n.depth_no_pose;
  c.depth_buffers_full = n.depth_buffers_full;
  c.camera_info_nonfinite = n.camera_info_nonfinite;
  c.setpoints_published = n.setpoints_published;
  c.setpoint_queue_full = setpoint_queue_full_;
  c.paths_published = n.paths_published;
  c.markers_published = n.markers_published;
  c.messages_recorded = n.messages_recorded;
  return c;
}

}  // namespace kestrel::ros
