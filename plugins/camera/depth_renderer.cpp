#include "plugins/camera/depth_renderer.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "executive/base/error.hpp"

namespace kestrel::camera {
namespace {

void on_embree_error(void* user, RTCError code, const char* message) {
  auto* last = static_cast<std::string*>(user);
  *last =
      "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : "");
}

// One Embree triangle geometry from our triangles, attached under `id`.
void attach_triangles(RTCDevice device, RTCScene scene, const models::Triangles& t, unsigned id) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), t.vertices.size()));
  auto* i = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), t.triangles.size()));
  if (v == nullptr || i == nullptr) {
    rtcReleaseGeometry(g);
    throw ConfigError("camera: Embree could not allocate a geometry buffer");
  }
  for (std::size_t k = 0; k < t.vertices.size(); ++k)
    for (int c = 0; c < 3; ++c) v[3 * k + c] = static_cast<float>(t.vertices[k][c]);
  for (std::size_t k = 0; k < t.triangles.size(); ++k)
    for (int c = 0; c < 3; ++c) i[3 * k + c] = static_cast<unsigned>(t.triangles[k][c]);
  rtcCommitGeometry(g);
  rtcAttachGeometryByID(scene, g, id);
  rtcReleaseGeometry(g);  // the scene holds it
}

RayLoop widest_supported(RayLoop widest) {
  for (int i = static_cast<int>(widest); i > 0; --i)
    if (DepthRenderer::cpu_supports(static_cast<RayLoop>(i))) return static_cast<RayLoop>(i);
  return RayLoop::kBaseline;
}

}  // namespace

DepthRenderer::DepthRenderer(const models::Scene& scene, const RenderOptions& options)
    : ray_loop_(widest_supported(options.widest_ray_loop)) {
  std::string& last_error = last_error_;
  // One thread: the BVH build runs in configure(), rendering on the calling thread only.
  device_ = rtcNewDevice("threads=1,set_affinity=0");
  if (device_ == nullptr) throw ConfigError("camera: cannot create an Embree device");
  rtcSetDeviceErrorFunction(device_, on_embree_error, &last_error);
  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);  // static scene: build once, trace often
  for (std::size_t k = 0; k < scene.obstacles.size(); ++k) {
    models::Triangles t;
    error_bound_m_ = std::max(
        error_bound_m_, models::tessellate(scene.obstacles[k].shape, options.tessellation, &t));
    triangle_count_ += t.triangles.size();
    attach_triangles(device_, scene_, t, static_cast<unsigned>(k));
  }
  if (options.render_ground && scene.ground_plane) {
    // The ground plane is intersected in closed form in render(); it only needs an id.
    ground_id_ = static_cast<std::uint32_t>(scene.obstacles.size());
    ground_z_m_ = scene.ground_z_m;
  }
  rtcCommitScene(scene_);
  if (rtcGetDeviceError(device_) != RTC_ERROR_NONE || !last_error.empty()) {
    const std::string what =
        last_error.empty() ? std::string("Embree failed to build the scene") : last_error;
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw ConfigError("camera: " + what);
  }
}

DepthRenderer::~DepthRenderer() {
  if (scene_ != nullptr) rtcReleaseScene(scene_);
  if (device_ != nullptr) rtcReleaseDevice(device_);
}

namespace {

// Everything one frame's ray loop needs, as plain floats: the loop is compiled for three
// instruction sets below, and Eigen types must not cross into an AVX2 or AVX-512 function
// (their alignment and layout differ between instruction sets).
struct FrameRays {
  float c0[3], c1[3], c2[3];  // direction of pixel (u, v) = c2 + u c0 + v c1
  float origin[3];
  float ground_height;  // camera z - ground z (<= 0: below ground, depth 0)
  bool ground;
  float min_depth, max_depth;
  int width, height;
  RTCScene scene;
  std::uint32_t ground_id;
};

// The frame's ray loop: 4 x 4 packets, rtcIntersect16, depth (and ids) out.
[[gnu::always_inline]] inline void trace_frame(const FrameRays& f, float* depth,
                                               std::uint32_t* ids) {
  const float inf = std::numeric_limits<float>::infinity();
  const float min_depth = f.min_depth, max_depth = f.max_depth;
  const float c0x = f.c0[0], c0y = f.c0[1], c0z = f.c0[2];
  const float c1x = f.c1[0], c1y = f.c1[1], c1z = f.c1[2];
  const float ground_height = f.ground_height;
  const bool ground = f.ground;

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  alignas(64) float lane_u[16], lane_v[16], ground_t[16];
  // Per-frame constants: Embree writes only tfar and the hit, so these stay set.
  for (int i = 0; i < 16; ++i) {
    lane_u[i] = static_cast<float>(i & 3);
    lane_v[i] = static_cast<float>(i >> 2);
    packet.ray.org_x[i] = f.origin[0];
    packet.ray.org_y[i] = f.origin[1];
    packet.ray.org_z[i] = f.origin[2];
    packet.ray.tnear[i] = 0.0f;
    packet.ray.time[i] = 0.0f;
    packet.ray.mask[i] = 0xFFFFFFFFu;
    packet.ray.id[i] = static_cast<unsigned>(i);
    packet.ray.flags[i] = 0;
    packet.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  const int W = f.width, H = f.height;
  for (int v0 = 0; v0 < H; v0 += 4) {
    for (int u0 = 0; u0 < W; u0 += 4) {
      const float fu = static_cast<float>(u0), fv = static_cast<float>(v0);
      const float bx = f.c2[0] + c0x * fu + c1x * fv;
      const float by = f.c2[1] + c0y * fu + c1y * fv;
      const float bz = f.c2[2] + c0z * fu + c1z * fv;
      for (int i = 0; i < 16; ++i) {  // vectorisable: selects, no branches
        packet.ray.dir_x[i] = bx + c0x * lane_u[i] + c1x * lane_v[i];
        packet.ray.dir_y[i] = by + c0y * lane_u[i] + c1y * lane_v[i];
        const float dz = bz + c0z * lane_u[i] + c1z * lane_v[i];
        packet.ray.dir_z[i] = dz;
        // Ground: z(t) = o_z + t dz reaches the ground at t = -height / dz (dz < 0).
        const float tg = std::max(0.0f, -ground_height / dz);
        const float t_ground = (ground && dz < 0.0f) ? tg : inf;
        ground_t[i] = t_ground;
        packet.ray.tfar[i] = t_ground < max_depth ? t_ground : max_depth;
        packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      const bool inside = u0 + 4 <= W && v0 + 4 <= H;
      for (int i = 0; i < 16; ++i)
        valid[i] = (inside || (u0 + (i & 3) < W && v0 + (i >> 2) < H)) ? -1 : 0;
      rtcIntersect16(valid, f.scene, &context, &packet);
      if (inside && ids == nullptr) {
        // The common case, branch-free over the 16 lanes (every select between 32-bit
        // values, so it vectorises): no Embree hit and no ground within range = sky.
        alignas(64) float lane_depth[16];
        for (int i = 0; i < 16; ++i) {
          const float z = packet.ray.tfar[i];
          const float seen_depth = z < min_depth ? 0.0f : z;
          const float ground_or_sky = ground_t[i] < max_depth ? seen_depth : inf;
          lane_depth[i] =
              packet.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID ? seen_depth : ground_or_sky;
        }
        for (int row = 0; row < 4; ++row)
          std::memcpy(depth + static_cast<std::size_t>(v0 + row) * static_cast<std::size_t>(W) +
                          static_cast<std::size_t>(u0),
                      lane_depth + 4 * row, 4 * sizeof(float));
        continue;
      }
      for (int i = 0; i < 16; ++i) {
        if (!valid[i]) continue;
        const int u = u0 + (i & 3), v = v0 + (i >> 2);
        const std::size_t at =
            static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
        // With no Embree hit, tfar is still min(ground, max_depth): the ground's depth.
        std::uint32_t id = packet.hit.geomID[i];
        if (id == RTC_INVALID_GEOMETRY_ID)
          id = ground_t[i] < max_depth ? f.ground_id : DepthRenderer::kNoHit;
        const float z = packet.ray.tfar[i];
        depth[at] = id == DepthRenderer::kNoHit ? inf : (z < min_depth ? 0.0f : z);
        if (ids != nullptr) ids[at] = id;
      }
    }
  }
}

// The loop compiled three times: for the baseline x86-64 the project builds for (SSE2,
// 4 lanes), for AVX2 (8 lanes; the Intel N100 our users fly has AVX2 but no AVX-512)
// and for AVX-512 (16 lanes, one packet field per instruction); the widest the CPU has
// is picked at run time. Why it pays: Embree's 16-wide kernels load each packet
// field (dir_x, tfar, ...) with one 64-byte load right after we wrote it; written as
// four 16-byte SSE stores, that load cannot be forwarded from the store buffer and
// stalls. Same IEEE single-precision operations in the same order and no FMA
// (-ffp-contract=off for this file, see CMakeLists.txt), so all three give the same bytes
// (tests/plugins/camera_test.cpp compares them).
void trace_frame_baseline(const FrameRays& f, float* depth, std::uint32_t* ids) {
  trace_frame(f, depth, ids);
}

#if defined(__x86_64__) && defined(__GNUC__)
[[gnu::target("avx2")]] void trace_frame_avx2(const FrameRays& f, float* depth,
                                              std::uint32_t* ids) {
  trace_frame(f, depth, ids);
}

[[gnu::target("avx512f,prefer-vector-width=512")]] void trace_frame_avx512(const FrameRays& f,
                                                                           float* depth,
                                                                           std::uint32_t* ids) {
  trace_frame(f, depth, ids);
}
#endif

}  // namespace

const char* to_string(RayLoop loop) {
  switch (loop) {
    case RayLoop::kBaseline: return "baseline";
    case RayLoop::kAvx2: return "avx2";
    case RayLoop::kAvx512: return "avx512";
  }
  return "?";
}

bool DepthRenderer::cpu_supports(RayLoop loop) {
  switch (loop) {
    case RayLoop::kBaseline: return true;
#if defined(__x86_64__) && defined(__GNUC__)
    case RayLoop::kAvx2: return __builtin_cpu_supports("avx2");
    case RayLoop::kAvx512: return __builtin_cpu_supports("avx512f");
#else
    default: return false;
#endif
  }
  return false;
}

void DepthRenderer::render(const Intrinsics& k, const Eigen::Vector3d& origin,
                           const Eigen::Matrix3d& R, float* depth, std::uint32_t* ids) const {
  FrameRays f;
  // Direction of pixel (u, v) = R (x, y, 1) with x = (u - cx) / fx, y = (v - cy) / fy,
  // NOT normalised: the ray parameter t is then the depth z itself.
  const Eigen::Vector3f c0 = R.col(0).cast<float>() / static_cast<float>(k.fx_px);
  const Eigen::Vector3f c1 = R.col(1).cast<float>() / static_cast<float>(k.fy_px);
  const Eigen::Vector3f c2 =
      (R.col(2) - R.col(0) * (k.cx_px / k.fx_px) - R.col(1) * (k.cy_px / k.fy_px)).cast<float>();
  const Eigen::Vector3f o = origin.cast<float>();
  for (int c = 0; c < 3; ++c) {
    f.c0[c] = c0[c];
    f.c1[c] = c1[c];
    f.c2[c] = c2[c];
    f.origin[c] = o[c];
  }
  // The ground is a plane: intersected in closed form (exact, and it shortens every ray
  // that looks down, so Embree searches less).
  f.ground = ground_id_ != kNoHit;
  f.ground_height = static_cast<float>(origin.z() - ground_z_m_);
  f.min_depth = static_cast<float>(k.min_depth_m);
  f.max_depth = static_cast<float>(k.max_depth_m);
  f.width = k.width_px;
  f.height = k.height_px;
  f.scene = scene_;
  f.ground_id = ground_id_;
#if defined(__x86_64__) && defined(__GNUC__)
  if (ray_loop_ == RayLoop::kAvx512) return trace_frame_avx512(f, depth, ids);
  if (ray_loop_ == RayLoop::kAvx2) return trace_frame_avx2(f, depth, ids);
#endif
  trace_frame_baseline(f, depth, ids);
}

}  // namespace kestrel::camera
