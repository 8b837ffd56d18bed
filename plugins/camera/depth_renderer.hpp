#pragma once
// Renders a scene into a depth image by ray casting with Embree 3 (one thread, coherent
// 4x4 packets with rtcIntersect16). The scene is tessellated once (models/scene/
// tessellate.hpp: circumscribed, so every hit lies within error_bound_m() of the true
// surface, on or outside it) and its BVH built in the constructor; render() then does
// no allocation, locking or I/O, and may be called from the real-time path.
//
// Depth convention: z along the optical axis (not the ray length), metres, float.
//   +inf  nothing within max_depth_m along the ray (free space seen, e.g. sky)
//   0     a return nearer than min_depth_m (too close for the sensor)
// Camera frame: x right, y down, z forward (optical axis); pixel (u, v) looks along
// ((u - cx) / fx, (v - cy) / fy, 1), u = column, v = row, both from 0 at the top left.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>

#include "models/scene/scene.hpp"
#include "models/scene/tessellate.hpp"

struct RTCDeviceTy;
struct RTCSceneTy;

namespace kestrel::camera {

struct Intrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 320, fy_px = 320, cx_px = 320, cy_px = 240;
  double min_depth_m = 0.1;
  double max_depth_m = 20.0;
};

// Builds of the per-pixel ray loop, narrowest first: the project's baseline x86-64
// (SSE2), AVX2 (Intel N100 and most x86 since 2013), AVX-512.
enum class RayLoop { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };
const char* to_string(RayLoop loop);

struct RenderOptions {
  models::TessellationOptions tessellation;
  bool render_ground = true;  // the scene's ground plane, when it has one
  // The widest build of the ray loop the renderer may use; it takes the widest at or
  // below this that the CPU has. Every build gives the same bytes (tests compare them);
  // the wider ones are faster (docs/camera.md). Narrower values are for tests/benches.
  RayLoop widest_ray_loop = RayLoop::kAvx512;
};

class DepthRenderer {
 public:
  static constexpr std::uint32_t kNoHit = std::numeric_limits<std::uint32_t>::max();

  // Throws ConfigError when Embree fails (the message names Embree's error).
  DepthRenderer(const models::Scene& scene, const RenderOptions& options);
  ~DepthRenderer();
  DepthRenderer(const DepthRenderer&) = delete;
  DepthRenderer& operator=(const DepthRenderer&) = delete;

  // Renders into depth[height_px * width_px] (row-major). `ids` (optional, same size)
  // receives the obstacle index hit per pixel, ground_id() for the ground, kNoHit else.
  // R_world_camera: camera axes (x right, y down, z forward) expressed in the world.
  void render(const Intrinsics& k, const Eigen::Vector3d& camera_position_world,
              const Eigen::Matrix3d& R_world_camera, float* depth,
              std::uint32_t* ids = nullptr) const;

  // Largest tessellation error over the scene's obstacles (m): a rendered hit point is
  // on or outside its obstacle and at most this far from its surface.
  double error_bound_m() const { return error_bound_m_; }
  std::uint32_t ground_id() const { return ground_id_; }
  std::size_t triangle_count() const { return triangle_count_; }
  // Whether this CPU can run a build of the ray loop, and which one this renderer uses.
  static bool cpu_supports(RayLoop loop);
  RayLoop ray_loop() const { return ray_loop_; }

 private:
  RTCDeviceTy* device_ = nullptr;
  RTCSceneTy* scene_ = nullptr;
  double error_bound_m_ = 0;
  std::uint32_t ground_id_ = kNoHit;
  double ground_z_m_ = 0;
  std::size_t triangle_count_ = 0;
  RayLoop ray_loop_ = RayLoop::kBaseline;
  std::string last_error_;  // written by Embree's error callback
};

// Camera placement from the body pose (FLU body, ENU world) and the mounting:
// R_body_camera's columns are the camera axes in the body frame (default: camera z =
// body x, camera x = -body y, camera y = -body z); t_body_camera the optical centre.
struct Mount {
  Eigen::Matrix3d R_body_camera = (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  Eigen::Vector3d t_body_camera_m = Eigen::Vector3d::Zero();
};

}  // namespace kestrel::camera
