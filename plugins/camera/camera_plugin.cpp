#include "plugins/camera/camera_plugin.hpp"

#include <cmath>
#include <cstdint>

#include "executive/base/prefault.hpp"
#include "executive/base/random.hpp"
#include "models/scene/scene.hpp"

extern const char kestrel_camera_yaml[];

namespace kestrel::camera {

void CameraPlugin::configure(PluginContext& ctx) {
  const Params defaults = Params::from_text(kestrel_camera_yaml, "plugins/camera/camera.yaml");
  const Params p =
      Params::overlay(Params::overlay_known(defaults, ctx.shared_params()), ctx.params());
  state_in_ = &ctx.input<msg::VehicleState>("state");
  depth_out_ = &ctx.output<msg::DepthFrame>("depth");

  intrinsics_.width_px = static_cast<int>(p.get_in_range("width_px", 1, 8192));
  intrinsics_.height_px = static_cast<int>(p.get_in_range("height_px", 1, 8192));
  if (p.get_double("width_px") != intrinsics_.width_px) p.fail("width_px", "must be an integer");
  if (p.get_double("height_px") != intrinsics_.height_px) p.fail("height_px", "must be an integer");
  intrinsics_.fx_px = p.get_positive("fx_px");
  intrinsics_.fy_px = p.get_positive("fy_px");
  intrinsics_.cx_px = p.get_double("cx_px");
  intrinsics_.cy_px = p.get_double("cy_px");
  intrinsics_.min_depth_m = p.get_in_range("min_depth_m", 0.0, 1e3);
  intrinsics_.max_depth_m = p.get_in_range("max_depth_m", 1e-3, 1e5);
  if (intrinsics_.max_depth_m <= intrinsics_.min_depth_m)
    p.fail("max_depth_m", "must be > min_depth_m");

  const auto r = p.get_doubles("rotation_body_from_camera");
  if (r.size() != 9) p.fail("rotation_body_from_camera", "must hold 9 numbers (row-major 3x3)");
  mount_.R_body_camera << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  if (!(mount_.R_body_camera.transpose() * mount_.R_body_camera).isIdentity(1e-6) ||
      std::abs(mount_.R_body_camera.determinant() - 1.0) > 1e-6)
    p.fail("rotation_body_from_camera", "must be a rotation (orthonormal, determinant +1)");
  mount_.t_body_camera_m = p.get_vec3("translation_body_from_camera_m");
  frame_intrinsics_ = {intrinsics_.width_px, intrinsics_.height_px, intrinsics_.fx_px,
                       intrinsics_.fy_px,    intrinsics_.cx_px,     intrinsics_.cy_px};
  frame_mount_ = {mount_.R_body_camera, mount_.t_body_camera_m};

  RenderOptions ro;
  ro.render_ground = p.get_bool("render_ground");
  ro.tessellation.segments = static_cast<int>(p.get_in_range("cylinder_segments", 3, 1024));
  ro.tessellation.rings = static_cast<int>(p.get_in_range("sphere_rings", 2, 1024));

  const std::string scene_file = p.get_string("scene_file");
  if (scene_file.empty())
    p.fail("scene_file", "the camera needs a scene (shared_params scene_file)");
  const models::Scene scene = models::load_scene(scene_file);
  renderer_ = std::make_unique<DepthRenderer>(scene, ro);

  NoiseOptions no;
  try {
    no.model = parse_noise_model(p.get_string("noise"));
  } catch (const ConfigError& e) {
    p.fail("noise", e.what());
  }
  no.focal_px = intrinsics_.fx_px;
  no.stereo.baseline_m = p.get_positive("stereo.baseline_m");
  no.stereo.disparity_sigma_px = p.get_in_range("stereo.disparity_sigma_px", 0.0, 100.0);
  no.stereo.subpixel_levels = static_cast<int>(p.get_in_range("stereo.subpixel_levels", 1, 1024));
  no.stereo.max_range_m = p.get_positive("stereo.max_range_m");
  no.stereo.edge_window_px = static_cast<int>(p.get_in_range("stereo.edge_window_px", 0, 64));
  no.stereo.edge_threshold_rel = p.get_in_range("stereo.edge_threshold_rel", 0.0, 1e3);
  no.stereo.edge_dropout_prob = p.get_in_range("stereo.edge_dropout_prob", 0.0, 1.0);
  no.dropout_probability = p.get_in_range("dropouts.probability", 0.0, 1.0);
  const auto seed = static_cast<std::uint64_t>(p.get_int("seed"));
  noise_ = std::make_unique<DepthNoise>(no, intrinsics_.width_px, intrinsics_.height_px,
                                        Random::derive(seed, "camera"));

  const auto pool_size = static_cast<std::size_t>(p.get_in_range("pool_size", 1, 1024));
  const std::size_t bytes = static_cast<std::size_t>(intrinsics_.width_px) *
                            static_cast<std::size_t>(intrinsics_.height_px) * sizeof(float);
  const int w = intrinsics_.width_px, h = intrinsics_.height_px;
  pool_ = std::make_unique<Pool<msg::DepthImage>>(pool_size, [&](msg::DepthImage& image) {
    image.width = w;
    image.height = h;
    image.encoding = msg::DepthEncoding::kF32;
    image.scale_m = 1.0;
    image.bytes.reserve(bytes);  // allocated, not yet touched
    populate_pages(image.bytes.data(), bytes);
    image.bytes.assign(bytes, 0);  // every page touched here, none in step()
  });
}

void CameraPlugin::step(const StepContext& ctx) {
  const msg::VehicleState* state = state_in_->latest();
  if (state == nullptr) {
    ++skipped_no_state_;
    ctx.warn("camera.no_state", "no vehicle state yet: no depth frame");
    return;
  }
  auto slot = pool_->acquire();
  if (!slot) {
    ++skipped_pool_;
    ctx.warn("camera.pool_exhausted", "every depth image is still held downstream: frame skipped");
    return;
  }
  const Eigen::Matrix3d R_world_body = state->orientation.normalized().toRotationMatrix();
  const Eigen::Matrix3d R_world_camera = R_world_body * mount_.R_body_camera;
  const Eigen::Vector3d camera_position = state->position_m + R_world_body * mount_.t_body_camera_m;
  float* depth = slot.value->f32();
  renderer_->render(intrinsics_, camera_position, R_world_camera, depth);
  noise_->apply(depth);

  msg::DepthFrame frame;
  frame.capture_ns = state->t_ns;
  frame.position_m = state->position_m;
  frame.orientation = state->orientation;
  frame.intrinsics = frame_intrinsics_;
  frame.mount = frame_mount_;
  frame.image = std::move(slot.handle);
  depth_out_->publish(frame);
  ++frames_;
}

void CameraPlugin::report(Report& report) const {
  report.add("camera.frames", frames_);
  report.add("camera.skipped_no_state", skipped_no_state_);
  report.add("camera.skipped_pool_exhausted", skipped_pool_);
  report.add("camera.noise", std::string(to_string(noise_->options().model)));
  report.add("camera.tessellation_error_bound_m", renderer_->error_bound_m());
}

KESTREL_REGISTER_PLUGIN("camera", CameraPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("camera", kestrel_camera_yaml, "plugins/camera/camera.yaml");

}  // namespace kestrel::camera
