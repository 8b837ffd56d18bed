#pragma once
// RosLink: the ROS 1 node inside the executive. It owns roscpp (node handle, subscribers,
// publishers, its own callback queue) and ONE non-realtime thread that spins that queue and
// publishes what the `ros` task hands it. The task (a realtime job) never calls ROS: it
// talks to this thread only through lock-free buffers preallocated in the constructor:
//
//   ROS thread -> task:  odometry   Mailbox<OdometrySample>  (newest wins)
//                        depth      SpscRing of buffer indices (filled / free), buffers
//                                   preallocated at max_image size; the task copies the
//                                   newest into its own Pool image and gives the buffer back
//   task -> ROS thread:  setpoints  SpscRing<Setpoint> (every one published, in order)
//                        horizon    Mailbox<PredictedHorizon>   (nav_msgs/Path)
//                        markers    Mailbox<Visualisation>      (MarkerArray, rate-limited)
//
// Input checks happen on the ROS thread, before anything reaches the task: a message with
// NaN / inf, an unexpected frame id, an unsupported encoding, an image larger than the
// buffers, or depth whose CameraInfo disagrees with the configured intrinsics is dropped
// and counted (counters(): atomics, read by the task's report()).
//
// Recording (record_bag): the ROS thread also writes what it takes and what it publishes to
// a bag, so a run's inputs and outputs open in rviz / rqt_bag and replay with rosbag play.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "executive/mailbox.hpp"
#include "executive/spsc_ring.hpp"
#include "plugins/ros/ros_types.hpp"

namespace kestrel::ros {

struct RosLinkConfig {
  std::string node_name = "kestrel";
  std::string depth_topic, camera_info_topic;
  std::string odometry_source = "odometry";  // odometry | pose_twist
  std::string odometry_topic, pose_topic, twist_topic;
  bool odometry_twist_in_body = true;
  std::string world_frame_id, body_frame_id, camera_frame_id;  // empty: any
  CameraIntrinsics expected;
  double intrinsics_tolerance_px = 0.5;
  int max_image_width_px = 1280, max_image_height_px = 720;
  int image_buffers = 4;
  std::int64_t pose_match_ns = 50'000'000;  // depth stamp <-> odometry stamp
  std::string setpoint_topic, path_topic, markers_topic;
  double vehicle_radius_m = 0.1;
  double markers_rate_hz = 10.0;
  int publish_queue = 16;
  // When set, the ROS thread writes every message it takes and every one it publishes to
  // this bag (librosbag_storage), stamped with the ROS time of receipt / publication.
  std::string record_bag;
};

// A received depth image in a preallocated buffer (ROS thread fills, task reads).
struct DepthBuffer {
  std::int64_t received_mono_ns = 0;
  std::int64_t stamp_ns = 0;
  int width = 0, height = 0;
  msg::DepthEncoding encoding = msg::DepthEncoding::kU16;
  double scale_m = 0.001;
  CameraIntrinsics intrinsics;
  OdometrySample pose;              // the odometry nearest to the image's stamp
  std::vector<std::uint8_t> bytes;  // reserved for the largest image; resized within it
};

// What the ROS thread dropped, and why (monotonic counts).
struct RosLinkCounters {
  std::int64_t odometry_received = 0, odometry_nonfinite = 0, odometry_wrong_frame = 0,
               odometry_no_twist = 0;
  std::int64_t depth_received = 0, depth_bad_encoding = 0, depth_too_large = 0,
               depth_wrong_frame = 0, depth_no_camera_info = 0, depth_intrinsics_mismatch = 0,
               depth_no_pose = 0, depth_buffers_full = 0, camera_info_nonfinite = 0;
  std::int64_t setpoints_published = 0, setpoint_queue_full = 0, paths_published = 0,
               markers_published = 0, messages_recorded = 0;
};

class RosLink {
 public:
  // Initialises roscpp once per process (no SIGINT handler: the executive owns signals),
  // checks the master named by ROS_MASTER_URI (ConfigError naming it when unreachable), and
  // advertises / subscribes. The thread starts with start().
  explicit RosLink(const RosLinkConfig& config);
  ~RosLink();
  RosLink(const RosLink&) = delete;
  RosLink& operator=(const RosLink&) = delete;

  void start();
  void stop();  // joins the thread and shuts the node's handles down

  // ---- task side (one thread at a time; lock-free, no allocation) ----
  // The newest odometry, or nullptr when none arrived yet; `fresh` tells whether it is new
  // since the last call.
  const OdometrySample* odometry(bool* fresh);
  // The newest filled depth buffer (older ones go back unread, counted as superseded), or
  // nullptr. Give it back with release_depth() once copied.
  const DepthBuffer* take_depth();
  void release_depth(const DepthBuffer* buffer);
  // Queues a setpoint for publication; false (counted) when the queue is full.
  bool post_setpoint(const Setpoint& setpoint);
  void post_horizon(const msg::PredictedHorizon& horizon) { horizon_box_.write(horizon); }
  void post_visualisation(const Visualisation& v) { visual_box_.write(v); }

  RosLinkCounters counters() const;
  std::int64_t depth_superseded() const { return depth_superseded_; }

  // CLOCK_MONOTONIC in ns (what received_mono_ns is measured in).
  static std::int64_t monotonic_ns();

 private:
  struct Node;  // roscpp objects (plugins/ros/ros_link.cpp): no ROS header leaks out
  void run();
  void publish_pending();

  RosLinkConfig config_;
  std::unique_ptr<Node> node_;
  std::thread thread_;
  std::atomic<bool> running_{false};

  Mailbox<OdometrySample> odometry_box_;
  std::vector<DepthBuffer> depth_buffers_;
  SpscRing<int> depth_filled_;  // ROS thread -> task
  SpscRing<int> depth_free_;    // task -> ROS thread
  std::int64_t depth_superseded_ = 0;
  SpscRing<Setpoint> setpoints_;
  std::atomic<std::int64_t> setpoint_queue_full_{0};
  Mailbox<msg::PredictedHorizon> horizon_box_;
  Mailbox<Visualisation> visual_box_;
};

}  // namespace kestrel::ros
