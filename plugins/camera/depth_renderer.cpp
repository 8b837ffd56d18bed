#include "plugins/camera/depth_renderer.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "executive/error.hpp"

namespace kestrel::camera {
namespace {

// Pixels per packet: kTileWidth x kTileHeight = 16 rays for rtcIntersect16.
constexpr int kTileWidth = 4;
constexpr int kTileHeight = 16 / kTileWidth;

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
  // The box every obstacle lies in (grown by the tessellation bound: the prisms are
  // circumscribed). A ray is clipped to it before Embree sees it; one that misses it
  // cannot hit an obstacle and is not traced at all (sky above a forest).
  Eigen::AlignedBox3d box;
  for (const auto& o : scene.obstacles) box.extend(models::bounding_box(o.shape));
  if (!box.isEmpty()) {
    const double grow = error_bound_m_ + 1e-3 * (1.0 + box.diagonal().norm());
    obstacles_min_ = (box.min().array() - grow).cast<float>();
    obstacles_max_ = (box.max().array() + grow).cast<float>();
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
  // The obstacles' box relative to the origin (slab test per ray below).
  const float lo_x = obstacles_min_.x() - o.x(), lo_y = obstacles_min_.y() - o.y(), lo_z = obstacles_min_.z() - o.z();
  const float hi_x = obstacles_max_.x() - o.x(), hi_y = obstacles_max_.y() - o.y(), hi_z = obstacles_max_.z() - o.z();

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  alignas(64) float lane_u[16], lane_v[16], ground_t[16];
  // Per-frame constants: Embree writes only tfar and the hit, so these stay set.
  for (int i = 0; i < 16; ++i) {
    lane_u[i] = static_cast<float>(i % kTileWidth);
    lane_v[i] = static_cast<float>(i / kTileWidth);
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
  for (int v0 = 0; v0 < H; v0 += kTileHeight) {
    for (int u0 = 0; u0 < W; u0 += kTileWidth) {
      const float fu = static_cast<float>(u0), fv = static_cast<float>(v0);
      const float bx = c2.x() + c0.x() * fu + c1.x() * fv;
      const float by = c2.y() + c0.y() * fu + c1.y() * fv;
      const float bz = c2.z() + c0.z() * fu + c1.z() * fv;
      const bool inside = u0 + kTileWidth <= W && v0 + kTileHeight <= H;
      int traced = 0;
      for (int i = 0; i < 16; ++i) {  // vectorisable: selects, no branches
        const float dx = bx + c0.x() * lane_u[i] + c1.x() * lane_v[i];
        const float dy = by + c0.y() * lane_u[i] + c1.y() * lane_v[i];
        const float dz = bz + c0.z() * lane_u[i] + c1.z() * lane_v[i];
        packet.ray.dir_x[i] = dx;
        packet.ray.dir_y[i] = dy;
        packet.ray.dir_z[i] = dz;
        // Ground: z(t) = o_z + t dz reaches the ground at t = -height / dz (dz < 0).
        const float tg = std::max(0.0f, -ground_height / dz);
        const float t_ground = (ground && dz < 0.0f) ? tg : inf;
        ground_t[i] = t_ground;
        // Slab test against the obstacles' box: [enter, leave]. A NaN (0 * inf for a ray
        // in a slab's plane) makes no comparison true, so it never drops a ray.
        const float ix = 1.0f / dx, iy = 1.0f / dy, iz = 1.0f / dz;
        const float ax = lo_x * ix, bxx = hi_x * ix, ay = lo_y * iy, byy = hi_y * iy, az = lo_z * iz, bzz = hi_z * iz;
        const float enter = std::max(std::max(std::min(ax, bxx), std::min(ay, byy)), std::min(az, bzz));
        const float leave = std::min(std::min(std::max(ax, bxx), std::max(ay, byy)), std::max(az, bzz));
        const float t_far = std::min(t_ground < max_depth ? t_ground : max_depth, leave);
        packet.ray.tfar[i] = t_far;
        packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        const bool in_image = inside || (u0 + i % kTileWidth < W && v0 + i / kTileWidth < H);
        const bool may_hit = !(enter > t_far) & !(leave < 0.0f);
        valid[i] = (in_image & may_hit) ? -1 : 0;
        traced += may_hit & in_image;
      }
      if (traced > 0) rtcIntersect16(valid, scene_, &context, &packet);
      if (inside && ids == nullptr) {
        // The common case, branch-free: an Embree hit at tfar, else the ground within
        // range, else sky.
        for (int row = 0; row < kTileHeight; ++row) {
          float* out = depth + static_cast<std::size_t>(v0 + row) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u0);
          for (int c = 0; c < kTileWidth; ++c) {
            const int i = kTileWidth * row + c;
            const bool hit = packet.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
            const float z = hit ? packet.ray.tfar[i] : ground_t[i];
            const bool seen = hit || ground_t[i] < max_depth;
            out[c] = !seen ? inf : (z < min_depth ? 0.0f : z);
          }
        }
        continue;
      }
      for (int i = 0; i < 16; ++i) {
        const int u = u0 + i % kTileWidth, v = v0 + i / kTileWidth;
        if (u >= W || v >= H) continue;
        const std::size_t at = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
        std::uint32_t id = packet.hit.geomID[i];
        float z = packet.ray.tfar[i];
        if (id == RTC_INVALID_GEOMETRY_ID) {
          id = ground_t[i] < max_depth ? ground_id_ : kNoHit;
          z = ground_t[i];
        }
        depth[at] = id == kNoHit ? inf : (z < min_depth ? 0.0f : z);
        if (ids != nullptr) ids[at] = id;
      }
    }
  }
}

}  // namespace kestrel::camera
