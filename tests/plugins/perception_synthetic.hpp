#pragma once
// A tiny exact ray caster for perception tests and benchmarks: planes, vertical poles
// (cylinders) and axis-aligned boxes seen by a pinhole camera (the paper's by default). Depth is
// the optical-axis distance z (what a depth camera reports), written as f32 or u16.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "plugins/messages/messages.hpp"
#include "plugins/perception/depth_processor.hpp"

namespace kestrel::perception::synthetic {

struct Plane {  // n . p = offset (n unit)
  Eigen::Vector3d normal;
  double offset;
};
struct Pole {  // vertical, infinite
  double x, y, radius;
};
struct Box {
  Eigen::Vector3d lo, hi;
};

struct Scene {
  std::vector<Plane> planes;
  std::vector<Pole> poles;
  std::vector<Box> boxes;

  // Smallest ray parameter t > 0 with origin + t dir on a surface, +inf when none.
  double hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& pl : planes) {
      const double den = pl.normal.dot(d);
      if (std::abs(den) < 1e-12) continue;
      const double t = (pl.offset - pl.normal.dot(o)) / den;
      if (t > 1e-9) best = std::min(best, t);
    }
    for (const auto& c : poles) {
      const double ox = o.x() - c.x, oy = o.y() - c.y;
      const double a = d.x() * d.x() + d.y() * d.y();
      const double b = 2 * (ox * d.x() + oy * d.y());
      const double cc = ox * ox + oy * oy - c.radius * c.radius;
      const double disc = b * b - 4 * a * cc;
      if (a < 1e-15 || disc < 0) continue;
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      if (t > 1e-9) best = std::min(best, t);
    }
    for (const auto& bx : boxes) {
      double t0 = 0, t1 = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int k = 0; k < 3 && !miss; ++k) {
        if (std::abs(d[k]) < 1e-15) {
          if (o[k] < bx.lo[k] || o[k] > bx.hi[k]) miss = true;
          continue;
        }
        double a = (bx.lo[k] - o[k]) / d[k], b = (bx.hi[k] - o[k]) / d[k];
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
        if (t0 > t1) miss = true;
      }
      if (!miss && t0 > 1e-9) best = std::min(best, t0);
    }
    return best;
  }

  // Distance from p to the nearest surface (for "points lie on the surfaces").
  double surface_distance(const Eigen::Vector3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& pl : planes) best = std::min(best, std::abs(pl.normal.dot(p) - pl.offset));
    for (const auto& c : poles)
      best = std::min(best, std::abs(std::hypot(p.x() - c.x, p.y() - c.y) - c.radius));
    for (const auto& bx : boxes) {
      const Eigen::Vector3d q = p.cwiseMax(bx.lo).cwiseMin(bx.hi);
      double d = (p - q).norm();
      if (d == 0) {  // inside: distance to the nearest face
        d = std::numeric_limits<double>::infinity();
        for (int k = 0; k < 3; ++k) d = std::min({d, p[k] - bx.lo[k], bx.hi[k] - p[k]});
      }
      best = std::min(best, d);
    }
    return best;
  }
};

// The paper's camera, as plugins/camera/camera.yaml makes it: 640 x 480, fx = fy = 320,
// centred, looking along body +x (camera x = -body y, camera y = -body z, z = body x).
inline msg::CameraIntrinsics paper_camera() { return {640, 480, 320.0, 320.0, 320.0, 240.0}; }
inline msg::CameraMount forward_mount() {
  msg::CameraMount m;
  m.rotation_body_from_camera << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return m;
}

// Renders the depth (metres along the optical axis) of every pixel; +inf where nothing is hit.
inline std::vector<float> render(const Scene& scene, const msg::CameraIntrinsics& c,
                                 const Eigen::Isometry3d& world_from_camera) {
  std::vector<float> depth(static_cast<std::size_t>(c.width_px) *
                           static_cast<std::size_t>(c.height_px));
  const Eigen::Vector3d o = world_from_camera.translation();
  for (int v = 0; v < c.height_px; ++v)
    for (int u = 0; u < c.width_px; ++u) {
      const Eigen::Vector3d ray_camera((u - c.cx_px) / c.fx_px, (v - c.cy_px) / c.fy_px,
                                       1.0);  // z = 1
      const double t = scene.hit(o, world_from_camera.linear() * ray_camera);
      depth[static_cast<std::size_t>(v * c.width_px + u)] = static_cast<float>(t);
    }
  return depth;
}

inline msg::DepthImage to_f32_image(const std::vector<float>& depth, int width, int height) {
  msg::DepthImage image;
  image.width = width;
  image.height = height;
  image.encoding = msg::DepthEncoding::kF32;
  image.bytes.resize(depth.size() * sizeof(float));
  std::memcpy(image.bytes.data(), depth.data(), image.bytes.size());
  return image;
}

// u16 with `scale_m` metres per unit; +inf and out-of-range become 0 (no return).
inline msg::DepthImage to_u16_image(const std::vector<float>& depth, int width, int height,
                                    double scale_m) {
  msg::DepthImage image;
  image.width = width;
  image.height = height;
  image.encoding = msg::DepthEncoding::kU16;
  image.scale_m = scale_m;
  image.bytes.resize(depth.size() * 2);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const double units = std::isfinite(depth[i]) ? std::round(depth[i] / scale_m) : 0.0;
    image.u16()[i] = static_cast<std::uint16_t>(units >= 1 && units < 65535 ? units : 0);
  }
  return image;
}

// A camera so mounted on a body at `position` with identity attitude (forward_mount():
// it looks along world +x).
inline Eigen::Isometry3d camera_at(const msg::CameraMount& mount, const Eigen::Vector3d& position) {
  Eigen::Isometry3d world_from_body = Eigen::Isometry3d::Identity();
  world_from_body.translation() = position;
  return world_from_body * body_from_camera(mount);
}

// A forest: poles of radius 0.15..0.3 m at density ~1/25 per m^2 ahead of the camera.
inline Scene forest(unsigned seed) {
  Scene s;
  unsigned state = seed * 2654435761u + 1;
  auto uniform = [&state](double lo, double hi) {
    state = state * 1664525u + 1013904223u;
    return lo + (hi - lo) * (state >> 8) / double(1u << 24);
  };
  for (int i = 0; i < 40; ++i)
    s.poles.push_back({uniform(1.5, 21.5), uniform(-25, 25), uniform(0.15, 0.3)});
  s.planes.push_back({Eigen::Vector3d(0, 0, 1), -1.5});  // ground 1.5 m below the camera
  return s;
}

}  // namespace kestrel::perception::synthetic
