#include "plugins/camera/depth_renderer.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "executive/error.hpp"

namespace kestrel::camera {
namespace {

void on_embree_error(void* user, RTCError code, const char* message) {
  auto* last = static_cast<std::string*>(user);
  *last = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : "");
}

// One Embree triangle geometry from our triangles, attached under `id`.
void attach_triangles(RTCDevice device, RTCScene scene, const models::Triangles& t, unsigned id) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), t.vertices.size()));
  auto* i = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), t.triangles.size()));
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

}  // namespace

DepthRenderer::DepthRenderer(const models::Scene& scene, const RenderOptions& options) {
  std::string& last_error = last_error_;
  // One thread: the BVH build runs in configure(), rendering on the calling thread only.
  device_ = rtcNewDevice("threads=1,set_affinity=0");
  if (device_ == nullptr) throw ConfigError("camera: cannot create an Embree device");
  rtcSetDeviceErrorFunction(device_, on_embree_error, &last_error);
  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);  // static scene: build once, trace often
  for (std::size_t k = 0; k < scene.obstacles.size(); ++k) {
    models::Triangles t;
    error_bound_m_ = std::max(error_bound_m_, models::tessellate(scene.obstacles[k].shape, options.tessellation, &t));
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
    const std::string what = last_error.empty() ? std::string("Embree failed to build the scene") : last_error;
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw ConfigError("camera: " + what);
  }
}

DepthRenderer::~DepthRenderer() {
  if (scene_ != nullptr) rtcReleaseScene(scene_);
  if (device_ != nullptr) rtcReleaseDevice(device_);
}

void DepthRenderer::render(const Intrinsics& k, const Eigen::Vector3d& origin, const Eigen::Matrix3d& R,
                           float* depth, std::uint32_t* ids) const {
  const float inf = std::numeric_limits<float>::infinity();
  const auto min_depth = static_cast<float>(k.min_depth_m);
  const auto max_depth = static_cast<float>(k.max_depth_m);
  // Direction of pixel (u, v) = R (x, y, 1) with x = (u - cx) / fx, y = (v - cy) / fy,
  // NOT normalised: the ray parameter t is then the depth z itself.
  const Eigen::Vector3f c0 = R.col(0).cast<float>() / static_cast<float>(k.fx_px);
  const Eigen::Vector3f c1 = R.col(1).cast<float>() / static_cast<float>(k.fy_px);
  const Eigen::Vector3f c2 = (R.col(2) - R.col(0) * (k.cx_px / k.fx_px) - R.col(1) * (k.cy_px / k.fy_px)).cast<float>();
  const Eigen::Vector3f o = origin.cast<float>();
  // The ground is a plane: intersected in closed form (exact, and it shortens every ray
  // that looks down, so Embree searches less).
  const bool ground = ground_id_ != kNoHit;
  const float ground_height = static_cast<float>(origin.z() - ground_z_m_);  // <= 0: below ground, depth 0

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
    packet.ray.org_x[i] = o.x();
    packet.ray.org_y[i] = o.y();
    packet.ray.org_z[i] = o.z();
    packet.ray.tnear[i] = 0.0f;
    packet.ray.time[i] = 0.0f;
    packet.ray.mask[i] = 0xFFFFFFFFu;
    packet.ray.id[i] = static_cast<unsigned>(i);
    packet.ray.flags[i] = 0;
    packet.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  const int W = k.width_px, H = k.height_px;
  for (int v0 = 0; v0 < H; v0 += 4) {
    for (int u0 = 0; u0 < W; u0 += 4) {
      const float fu = static_cast<float>(u0), fv = static_cast<float>(v0);
      const float bx = c2.x() + c0.x() * fu + c1.x() * fv;
      const float by = c2.y() + c0.y() * fu + c1.y() * fv;
      const float bz = c2.z() + c0.z() * fu + c1.z() * fv;
      for (int i = 0; i < 16; ++i) {  // vectorisable: selects, no branches
        packet.ray.dir_x[i] = bx + c0.x() * lane_u[i] + c1.x() * lane_v[i];
        packet.ray.dir_y[i] = by + c0.y() * lane_u[i] + c1.y() * lane_v[i];
        const float dz = bz + c0.z() * lane_u[i] + c1.z() * lane_v[i];
        packet.ray.dir_z[i] = dz;
        // Ground: z(t) = o_z + t dz reaches the ground at t = -height / dz (dz < 0).
        const float tg = std::max(0.0f, -ground_height / dz);
        const float t_ground = (ground && dz < 0.0f) ? tg : inf;
        ground_t[i] = t_ground;
        packet.ray.tfar[i] = t_ground < max_depth ? t_ground : max_depth;
        packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      const bool inside = u0 + 4 <= W && v0 + 4 <= H;
      for (int i = 0; i < 16; ++i) valid[i] = (inside || (u0 + (i & 3) < W && v0 + (i >> 2) < H)) ? -1 : 0;
      rtcIntersect16(valid, scene_, &context, &packet);
      if (inside && ids == nullptr) {
        // The common case, branch-free: no Embree hit and no ground within range = sky.
        for (int row = 0; row < 4; ++row) {
          float* out = depth + static_cast<std::size_t>(v0 + row) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u0);
          for (int c = 0; c < 4; ++c) {
            const int i = 4 * row + c;
            const bool seen = packet.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID || ground_t[i] < max_depth;
            const float z = packet.ray.tfar[i];
            out[c] = !seen ? inf : (z < min_depth ? 0.0f : z);
          }
        }
        continue;
      }
      for (int i = 0; i < 16; ++i) {
        if (!valid[i]) continue;
        const int u = u0 + (i & 3), v = v0 + (i >> 2);
        const std::size_t at = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
        // With no Embree hit, tfar is still min(ground, max_depth): the ground's depth.
        std::uint32_t id = packet.hit.geomID[i];
        if (id == RTC_INVALID_GEOMETRY_ID) id = ground_t[i] < max_depth ? ground_id_ : kNoHit;
        const float z = packet.ray.tfar[i];
        depth[at] = id == kNoHit ? inf : (z < min_depth ? 0.0f : z);
        if (ids != nullptr) ids[at] = id;
      }
    }
  }
}

}  // namespace kestrel::camera
