#include "plugins/sequence/sequence_player.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "executive/base/prefault.hpp"

extern const char kestrel_sequence_yaml[];  // the embedded plugins/sequence/sequence.yaml

namespace kestrel::sequence {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kMaxWarningsPrinted = 20;

Eigen::Quaterniond rpy_deg(const Eigen::Vector3d& rpy) {
  const double k = kPi / 180.0;
  return (Eigen::AngleAxisd(rpy.z() * k, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y() * k, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x() * k, Eigen::Vector3d::UnitX()))
      .normalized();
}

void rotate(models::SequencePose& p, const Eigen::Quaterniond& r) {
  p.position_m = r * p.position_m;
  p.orientation = (r * p.orientation).normalized();
  p.velocity_mps = r * p.velocity_mps;
  if (p.thrust_accel_mps2) p.thrust_accel_mps2 = r * *p.thrust_accel_mps2;
}

}  // namespace

void SequencePlayer::configure(PluginContext& ctx) {
  const Params defaults =
      Params::from_text(kestrel_sequence_yaml, "plugins/sequence/sequence.yaml");
  const Params p = Params::overlay(defaults, ctx.params());
  state_out_ = &ctx.output<msg::VehicleState>("state");
  depth_out_ = &ctx.output<msg::DepthFrame>("depth");
  goal_out_ = &ctx.output<msg::Goal>("goal");

  models::SequenceOptions o;
  o.path = p.get_string("source");
  if (o.path.empty()) p.fail("source", "give the sequence to play (kestrel replay SEQ)");
  try {
    o.layout = models::sequence_layout_from_name(p.get_string("layout"));
  } catch (const ConfigError& e) {
    p.fail("layout", e.what());
  }
  o.max_difference_s = p.get_in_range("max_difference_s", 1e-6, 10.0);
  o.max_gap_s = p.get_in_range("max_gap_s", 1e-6, 1e6);
  o.frame_rate_hz = p.get_in_range("frame_rate_hz", 1e-3, 1e4);
  o.max_bytes = p.get_in_range("max_sequence_mb", 1.0, 1e6) * 1e6;
  const std::vector<double> k = p.get_doubles("intrinsics_px");
  if (!k.empty()) {
    if (k.size() != 4 || !(k[0] > 0 && k[1] > 0) || !std::isfinite(k[2]) || !std::isfinite(k[3]))
      p.fail("intrinsics_px", "must be [fx, fy, cx, cy] with fx, fy > 0");
    models::SequenceCamera c;
    c.fx_px = k[0], c.fy_px = k[1], c.cx_px = k[2], c.cy_px = k[3];
    o.camera = c;
  }
  o.depth_topic = p.get_string("depth_topic");
  o.camera_info_topic = p.get_string("camera_info_topic");
  o.pose_topic = p.get_string("pose_topic");

  {
    const auto r = p.get_doubles("rotation_body_from_camera");
    if (r.size() != 9) p.fail("rotation_body_from_camera", "must hold 9 numbers (row-major 3x3)");
    for (int i = 0; i < 9; ++i)
      mount_.rotation_body_from_camera(i / 3, i % 3) = r[static_cast<std::size_t>(i)];
    const Eigen::Matrix3d& m = mount_.rotation_body_from_camera;
    if (!((m * m.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
          std::abs(m.determinant() - 1.0) < 1e-6))
      p.fail("rotation_body_from_camera", "must be a rotation (orthonormal, determinant +1)");
    mount_.translation_body_from_camera_m = p.get_vec3("translation_body_from_camera_m");
    q_camera_body_ = Eigen::Quaterniond(Eigen::Matrix3d(m.transpose())).normalized();
  }
  world_rotation_ = rpy_deg(p.get_vec3("world_rotation_rpy_deg"));

  sequence_ = models::load_sequence(o);
  for (std::size_t i = 0; i < sequence_.warnings.size() && i < kMaxWarningsPrinted; ++i)
    std::fprintf(stderr, "%s\n", sequence_.warnings[i].c_str());
  if (sequence_.warnings.size() > kMaxWarningsPrinted)
    std::fprintf(stderr, "kestrel: %s: %zu more warnings like these\n", o.path.c_str(),
                 sequence_.warnings.size() - kMaxWarningsPrinted);
  for (models::SequencePose& pose : sequence_.poses) rotate(pose, world_rotation_);
  for (models::SequenceFrame& f : sequence_.frames) rotate(f.pose, world_rotation_);

  const std::vector<double> g = p.get_doubles("goal_m");
  if (!g.empty()) {
    if (g.size() != 3 || !std::isfinite(g[0]) || !std::isfinite(g[1]) || !std::isfinite(g[2]))
      p.fail("goal_m", "must be [x, y, z] (finite, metres) or empty");
    goal_.position_m = Eigen::Vector3d(g[0], g[1], g[2]);
  } else {
    const double d = p.get_in_range("goal_distance_m", 0.01, 1e6);
    const models::SequencePose& first =
        sequence_.frames.empty() ? sequence_.poses.front() : sequence_.frames.front().pose;
    // Ahead along the camera's optical axis, levelled (a camera looking down would put
    // the goal under the floor): its horizontal part, at the camera's height; the axis
    // itself only when it points straight up or down.
    Eigen::Vector3d axis = first.orientation * Eigen::Vector3d::UnitZ();
    if (!sequence_.poses_are_camera)
      axis = first.orientation * (mount_.rotation_body_from_camera * Eigen::Vector3d::UnitZ());
    Eigen::Vector3d level(axis.x(), axis.y(), 0.0);
    if (level.norm() < 1e-3) level = axis;
    goal_.position_m = first.position_m + d * level.normalized();
  }
  goal_.desired_speed_mps = 0.0;  // the MPC's own speed_mps
  end_ns_ = sequence_.end_ns() + from_seconds(p.get_in_range("end_after_s", 0.0, 1e6));

  std::size_t max_bytes = 0;
  for (const models::SequenceFrame& f : sequence_.frames)
    max_bytes = std::max(max_bytes, f.bytes.size());
  const auto pool_size = static_cast<std::size_t>(p.get_in_range("image_pool_size", 2, 1024));
  pool_ = std::make_unique<Pool<msg::DepthImage>>(pool_size, [&](msg::DepthImage& image) {
    image.bytes.reserve(max_bytes);
    if (max_bytes > 0) populate_pages(image.bytes.data(), max_bytes);
  });
}

void SequencePlayer::body_pose(const models::SequencePose& p, Eigen::Vector3d& position,
                               Eigen::Quaterniond& orientation) const {
  if (!sequence_.poses_are_camera) {
    position = p.position_m;
    orientation = p.orientation;
    return;
  }
  orientation = (p.orientation * q_camera_body_).normalized();
  position = p.position_m - orientation * mount_.translation_body_from_camera_m;
}

msg::VehicleState SequencePlayer::to_state(const models::SequencePose& p) const {
  msg::VehicleState s;
  s.t_ns = p.t_ns;
  body_pose(p, s.position_m, s.orientation);
  s.velocity_mps = p.velocity_mps;
  if (p.thrust_accel_mps2) s.thrust_accel_mps2 = *p.thrust_accel_mps2;
  const Eigen::Matrix3d r = s.orientation.toRotationMatrix();
  s.yaw_rad = std::atan2(r(1, 0), r(0, 0));
  return s;
}

void SequencePlayer::step(const StepContext& ctx) {
  const Nanoseconds now = ctx.release_ns;
  if (!goal_sent_) {
    goal_out_->publish(goal_);
    goal_sent_ = true;
  }
  const auto& poses = sequence_.poses;
  std::size_t newest = next_pose_;
  while (newest < poses.size() && poses[newest].t_ns <= now) ++newest;
  if (newest > next_pose_) {
    state_out_->publish(to_state(poses[newest - 1]));
    ++states_;
    next_pose_ = newest;
  }

  const auto& frames = sequence_.frames;
  std::size_t f = next_frame_;
  while (f < frames.size() && frames[f].t_ns <= now) ++f;
  if (f > next_frame_) {
    superseded_ += static_cast<std::int64_t>(f - next_frame_ - 1);
    next_frame_ = f;
    const models::SequenceFrame& src = frames[f - 1];
    auto slot = pool_->acquire();
    if (!slot) {
      ++pool_exhausted_;
      ctx.warn("sequence.pool_exhausted",
               "every depth image is still held downstream: frame skipped");
    } else {
      msg::DepthImage& image = *slot.value;
      image.width = src.camera.width_px;
      image.height = src.camera.height_px;
      image.encoding = src.f32 ? msg::DepthEncoding::kF32 : msg::DepthEncoding::kU16;
      image.scale_m = src.scale_m;
      image.bytes.resize(src.bytes.size());  // within the reserved capacity
      std::memcpy(image.bytes.data(), src.bytes.data(), src.bytes.size());
      msg::DepthFrame frame;
      frame.capture_ns = src.t_ns;
      body_pose(src.pose, frame.position_m, frame.orientation);
      frame.intrinsics.width_px = src.camera.width_px;
      frame.intrinsics.height_px = src.camera.height_px;
      frame.intrinsics.fx_px = src.camera.fx_px;
      frame.intrinsics.fy_px = src.camera.fy_px;
      frame.intrinsics.cx_px = src.camera.cx_px;
      frame.intrinsics.cy_px = src.camera.cy_px;
      frame.mount = mount_;
      frame.image = std::move(slot.handle);
      depth_out_->publish(frame);
      ++frames_;
    }
  }
  if (now >= end_ns_ && ctx.run != nullptr)
    ctx.run->request_stop("sequence_end", 0, "sequence: the recording ended");
}

void SequencePlayer::report(Report& report) const {
  report.add("sequence.layout", std::string(models::sequence_layout_name(sequence_.layout)));
  report.add("sequence.origin_s", sequence_.origin_s);
  report.add("sequence.frames_recorded", static_cast<std::int64_t>(sequence_.frames.size()));
  report.add("sequence.poses_recorded", static_cast<std::int64_t>(sequence_.poses.size()));
  report.add("sequence.warnings", static_cast<std::int64_t>(sequence_.warnings.size()));
  report.add("sequence.states_published", states_);
  report.add("sequence.frames_published", frames_);
  report.add("sequence.frames_superseded", superseded_);
  report.add("sequence.pool_exhausted", pool_exhausted_);
  report.add("sequence.goal_x_m", goal_.position_m.x());
  report.add("sequence.goal_y_m", goal_.position_m.y());
  report.add("sequence.goal_z_m", goal_.position_m.z());
}

KESTREL_REGISTER_PLUGIN("sequence", SequencePlayer);
KESTREL_REGISTER_PLUGIN_DEFAULTS("sequence", kestrel_sequence_yaml,
                                 "plugins/sequence/sequence.yaml");

}  // namespace kestrel::sequence
