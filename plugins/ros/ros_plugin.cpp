#include "plugins/ros/ros_plugin.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "executive/base/prefault.hpp"
#include "models/obstacle_map/obstacle_map.hpp"

extern const char kestrel_ros_yaml[];

namespace kestrel::ros {
namespace {

std::int64_t ms_to_ns(double ms) { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }

RosLinkConfig load_config(const Params& p) {
  RosLinkConfig c;
  c.node_name = p.get_string("node_name");
  c.depth_topic = p.get_string("depth_topic");
  c.camera_info_topic = p.get_string("camera_info_topic");
  c.odometry_source = p.get_string("odometry_source");
  if (c.odometry_source != "odometry" && c.odometry_source != "pose_twist")
    p.fail("odometry_source",
           "must be \"odometry\" or \"pose_twist\" (got \"" + c.odometry_source + "\")");
  c.odometry_topic = p.get_string("odometry_topic");
  c.pose_topic = p.get_string("pose_topic");
  c.twist_topic = p.get_string("twist_topic");
  c.odometry_twist_in_body = p.get_bool("odometry_twist_in_body");
  c.world_frame_id = p.get_string("world_frame_id");
  c.body_frame_id = p.get_string("body_frame_id");
  c.camera_frame_id = p.get_string("camera_frame_id");
  c.expected.width_px = static_cast<int>(p.get_in_range("expected_width_px", 1, 16384));
  c.expected.height_px = static_cast<int>(p.get_in_range("expected_height_px", 1, 16384));
  c.expected.fx_px = p.get_positive("expected_fx_px");
  c.expected.fy_px = p.get_positive("expected_fy_px");
  c.expected.cx_px = p.get_double("expected_cx_px");
  c.expected.cy_px = p.get_double("expected_cy_px");
  c.intrinsics_tolerance_px = p.get_in_range("intrinsics_tolerance_px", 0.0, 100.0);
  c.max_image_width_px = static_cast<int>(p.get_in_range("max_image_width_px", 1, 16384));
  c.max_image_height_px = static_cast<int>(p.get_in_range("max_image_height_px", 1, 16384));
  if (c.expected.width_px > c.max_image_width_px || c.expected.height_px > c.max_image_height_px)
    p.fail("expected_width_px", "the expected image is larger than max_image_width/height_px");
  c.image_buffers = static_cast<int>(p.get_in_range("image_buffers", 2, 64));
  if (!is_power_of_two(static_cast<std::size_t>(c.image_buffers)))
    p.fail("image_buffers", "must be a power of two (got " + std::to_string(c.image_buffers) + ")");
  c.pose_match_ns = ms_to_ns(p.get_in_range("pose_match_ms", 0.0, 10'000.0));
  c.setpoint_topic = p.get_string("setpoint_topic");
  c.path_topic = p.get_string("path_topic");
  c.markers_topic = p.get_string("markers_topic");
  c.vehicle_radius_m = p.get_positive("vehicle_radius_m");
  c.markers_rate_hz = p.get_in_range("markers_rate_hz", 0.1, 1000.0);
  c.record_bag = p.get_string("record_bag");
  c.publish_queue = static_cast<int>(p.get_in_range("publish_queue", 2, 4096));
  if (!is_power_of_two(static_cast<std::size_t>(c.publish_queue)))
    p.fail("publish_queue", "must be a power of two (got " + std::to_string(c.publish_queue) + ")");
  return c;
}

}  // namespace

void RosPlugin::configure(PluginContext& ctx) {
  const Params defaults = Params::from_text(kestrel_ros_yaml, "plugins/ros/ros.yaml");
  const Params p =
      Params::overlay(Params::overlay_known(defaults, ctx.shared_params()), ctx.params());
  state_out_ = &ctx.output<msg::VehicleState>("state");
  depth_out_ = &ctx.output<msg::DepthFrame>("depth");
  {
    const auto r = p.get_doubles("rotation_body_from_camera");
    if (r.size() != 9) p.fail("rotation_body_from_camera", "must hold 9 numbers (row-major 3x3)");
    for (int i = 0; i < 9; ++i)
      camera_mount_.rotation_body_from_camera(i / 3, i % 3) = r[static_cast<std::size_t>(i)];
    const Eigen::Matrix3d& m = camera_mount_.rotation_body_from_camera;
    if (!((m * m.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
          std::abs(m.determinant() - 1.0) < 1e-6))
      p.fail("rotation_body_from_camera", "must be a rotation (orthonormal, determinant +1)");
    camera_mount_.translation_body_from_camera_m = p.get_vec3("translation_body_from_camera_m");
  }
  command_in_ = &ctx.input<msg::AccelerationCommand>("command");
  horizon_in_ = &ctx.input<msg::PredictedHorizon>("horizon");
  obstacles_in_ = &ctx.input<msg::ObstacleSnapshot>("obstacles");

  const RosLinkConfig config = load_config(p);
  limits_.odometry_timeout_ns = ms_to_ns(p.get_in_range("odometry_timeout_ms", 1.0, 60'000.0));
  limits_.depth_timeout_ns = ms_to_ns(p.get_in_range("depth_timeout_ms", 1.0, 60'000.0));
  limits_.command_timeout_ns = ms_to_ns(p.get_in_range("command_timeout_ms", 1.0, 60'000.0));
  stop_after_silence_ns_ = static_cast<std::int64_t>(
      std::llround(p.get_in_range("stop_after_silence_s", 0.0, 1e6) * 1e9));
  max_marker_points_ = static_cast<int>(p.get_in_range("max_marker_points", 0, kMaxMarkerPoints));

  const auto pool_size = static_cast<std::size_t>(p.get_in_range("image_pool_size", 1, 1024));
  const std::size_t max_bytes = static_cast<std::size_t>(config.max_image_width_px) *
                                static_cast<std::size_t>(config.max_image_height_px) * 4;
  pool_ = std::make_unique<Pool<msg::DepthImage>>(pool_size, [&](msg::DepthImage& image) {
    image.bytes.reserve(max_bytes);
    populate_pages(image.bytes.data(), max_bytes);
  });
  visual_ = std::make_unique<Visualisation>();
  link_ = std::make_unique<RosLink>(config);
  link_->start();
}

void RosPlugin::forward_depth(const StepContext& ctx, std::int64_t now_mono) {
  const DepthBuffer* b = link_->take_depth();
  if (b == nullptr) return;
  auto slot = pool_->acquire();
  if (!slot) {
    ++pool_exhausted_;
    ctx.warn("ros.pool_exhausted", "every depth image is still held downstream: frame skipped");
    link_->release_depth(b);
    return;
  }
  msg::DepthImage& image = *slot.value;
  image.width = b->width;
  image.height = b->height;
  image.encoding = b->encoding;
  image.scale_m = b->scale_m;
  image.bytes.resize(b->bytes.size());  // within the reserved capacity
  std::memcpy(image.bytes.data(), b->bytes.data(), b->bytes.size());
  msg::DepthFrame frame;
  frame.capture_ns = b->received_mono_ns - mono_minus_logical_ns_;
  frame.position_m = b->pose.position_m;
  frame.orientation = b->pose.orientation;
  // The frame carries its camera: the intrinsics of the CameraInfo that came with it, the
  // mount from ros.yaml (perception has no copy of either).
  frame.intrinsics.width_px = b->intrinsics.width_px;
  frame.intrinsics.height_px = b->intrinsics.height_px;
  frame.intrinsics.fx_px = b->intrinsics.fx_px;
  frame.intrinsics.fy_px = b->intrinsics.fy_px;
  frame.intrinsics.cx_px = b->intrinsics.cx_px;
  frame.intrinsics.cy_px = b->intrinsics.cy_px;
  frame.mount = camera_mount_;
  frame.image = std::move(slot.handle);
  last_depth_mono_ns_ = b->received_mono_ns;
  link_->release_depth(b);
  depth_out_->publish(frame);
  ++frames_;
  (void)now_mono;
}

void RosPlugin::post_visualisation(const msg::VehicleState& state) {
  Visualisation& v = *visual_;
  v.t_ns = state.t_ns;
  v.vehicle_m = state.position_m;
  v.obstacle_points = v.edge_points = 0;
  const msg::ObstacleSnapshot* snap = obstacles_in_->latest();
  if (snap != nullptr && snap->map) {
    const auto& obstacles = snap->map->current_frame().cloud;
    const auto& edges = snap->map->edges();
    const std::size_t budget = static_cast<std::size_t>(max_marker_points_);
    const std::size_t no = std::min(obstacles.size(), budget);
    const std::size_t ne = std::min(edges.size(), budget - no);
    // Evenly strided subsets when there are more points than the budget.
    for (std::size_t i = 0; i < no; ++i)
      v.points[static_cast<std::size_t>(v.obstacle_points++)] =
          obstacles.point(i * obstacles.size() / std::max<std::size_t>(no, 1));
    for (std::size_t i = 0; i < ne; ++i)
      v.points[static_cast<std::size_t>(v.obstacle_points + v.edge_points++)] =
          edges.point(i * edges.size() / std::max<std::size_t>(ne, 1));
  }
  link_->post_visualisation(v);
}

void RosPlugin::step(const StepContext& ctx) {
  const std::int64_t now_mono = RosLink::monotonic_ns();
  if (!started_) {
    mono_minus_logical_ns_ = now_mono - ctx.release_ns;
    started_ = true;
  }
  const std::int64_t now = now_mono - mono_minus_logical_ns_;  // this job, executive time

  bool fresh = false;
  const OdometrySample* odom = link_->odometry(&fresh);
  if (odom != nullptr && fresh) {
    msg::VehicleState s;
    s.t_ns = odom->received_mono_ns - mono_minus_logical_ns_;
    s.position_m = odom->position_m;
    s.orientation = odom->orientation;
    s.velocity_mps = odom->velocity_mps;
    s.angular_velocity_radps = odom->angular_velocity_radps;
    s.yaw_rad = yaw_of(odom->orientation);
    // The point-mass model's `a`: what we last commanded (hover before the first command).
    if (const msg::AccelerationCommand* c = command_in_->latest();
        c != nullptr && c->accel_mps2.allFinite())
      s.thrust_accel_mps2 = c->accel_mps2;
    state_out_->publish(s);
    last_state_ = s;
    have_state_ = true;
    ++states_;
  }
  forward_depth(ctx, now_mono);

  msg::PredictedHorizon h;
  while (horizon_in_->pop(h)) {
    horizon_ = h;
    have_horizon_ = true;
    link_->post_horizon(horizon_);
  }

  const msg::AccelerationCommand* command = command_in_->latest();
  SetpointInputs in;
  in.odometry_age_ns = odom != nullptr ? now_mono - odom->received_mono_ns : -1;
  in.depth_age_ns = last_depth_mono_ns_ >= 0 ? now_mono - last_depth_mono_ns_ : -1;
  in.command = command;
  in.command_age_ns = command != nullptr ? now - command->t_ns : -1;
  in.horizon =
      (have_horizon_ && command != nullptr && horizon_.t_ns == command->t_ns) ? &horizon_ : nullptr;
  in.hold_yaw_rad = have_state_ ? last_state_.yaw_rad : 0.0;
  BrakeReason reason = BrakeReason::kNone;
  const Setpoint setpoint = decide_setpoint(in, limits_, &reason);
  if (reason != BrakeReason::kNone) {
    ++brakes_[static_cast<int>(reason)];
    char text[128];
    std::snprintf(text, sizeof text, "ros: braking: %s (%lld setpoints braked for it so far)",
                  to_string(reason), static_cast<long long>(brakes_[static_cast<int>(reason)]));
    ctx.warn("ros.brake", text);
  } else {
    ++tracking_;
  }
  link_->post_setpoint(setpoint);
  ++setpoints_;
  if (stop_after_silence_ns_ > 0 && odom != nullptr && ctx.run != nullptr &&
      in.odometry_age_ns > stop_after_silence_ns_)
    ctx.run->request_stop("inputs_silent", 0, "ros: odometry silent for stop_after_silence_s");
  if (have_state_) post_visualisation(last_state_);
}

void RosPlugin::stop() {
  if (link_) link_->stop();
}

void RosPlugin::report(Report& report) const {
  report.add("ros.setpoints", setpoints_);
  report.add("ros.setpoints_tracking", tracking_);
  for (int r = 1; r < static_cast<int>(BrakeReason::kCount); ++r)
    report.add(std::string("ros.brake.") + to_string(static_cast<BrakeReason>(r)), brakes_[r]);
  report.add("ros.states_forwarded", states_);
  report.add("ros.depth_frames_forwarded", frames_);
  report.add("ros.depth_pool_exhausted", pool_exhausted_);
  if (!link_) return;
  const RosLinkCounters c = link_->counters();
  report.add("ros.depth_superseded", link_->depth_superseded());
  report.add("ros.odometry_received", c.odometry_received);
  report.add("ros.odometry_nonfinite", c.odometry_nonfinite);
  report.add("ros.odometry_wrong_frame", c.odometry_wrong_frame);
  report.add("ros.odometry_no_twist", c.odometry_no_twist);
  report.add("ros.depth_received", c.depth_received);
  report.add("ros.depth_bad_encoding", c.depth_bad_encoding);
  report.add("ros.depth_too_large", c.depth_too_large);
  report.add("ros.depth_wrong_frame", c.depth_wrong_frame);
  report.add("ros.depth_no_camera_info", c.depth_no_camera_info);
  report.add("ros.depth_intrinsics_mismatch", c.depth_intrinsics_mismatch);
  report.add("ros.depth_no_pose", c.depth_no_pose);
  report.add("ros.depth_buffers_full", c.depth_buffers_full);
  report.add("ros.camera_info_nonfinite", c.camera_info_nonfinite);
  report.add("ros.setpoints_published", c.setpoints_published);
  report.add("ros.setpoint_queue_full", c.setpoint_queue_full);
  report.add("ros.paths_published", c.paths_published);
  report.add("ros.markers_published", c.markers_published);
  report.add("ros.messages_recorded", c.messages_recorded);
}

KESTREL_REGISTER_PLUGIN("ros", RosPlugin);

}  // namespace kestrel::ros
