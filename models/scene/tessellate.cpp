#include "models/scene/tessellate.hpp"

#include <algorithm>
#include <cmath>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {

// Circumradius of a triangle: |ab| |bc| |ca| / (4 area).
double circumradius(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double area2 = (b - a).cross(c - a).norm();  // twice the area
  if (area2 <= 0) return 0;
  return (a - b).norm() * (b - c).norm() * (c - a).norm() / (2 * area2);
}

struct Frame {
  Eigen::Vector3d u, v, w;  // w = axis
};
Frame frame_of(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d w = axis.normalized();
  const Eigen::Vector3d u = w.unitOrthogonal();
  return {u, w.cross(u), w};
}

// A "round" shape: a core (a point or a segment from -half_len to +half_len along w)
// swept by a radius. Built with unit vertex radius in a local frame; returns the worst
// (smallest) guaranteed distance of any triangle to the core, for unit vertex radius.
struct RoundMesh {
  std::vector<Eigen::Vector3d> local;  // unit vertex radius, about the core
  std::vector<Eigen::Vector3i> tris;
  double min_clearance = 1.0;
};

// Sphere rings from latitude lat0 to lat1 (radians), `bands` bands, `n` segments, centred
// at z = z_offset (caps of a capsule are shifted by +-half_len after the fact).
// Latitude +-pi/2 is a single pole vertex.
void add_cap(RoundMesh& m, int n, int bands, double lat0, double lat1, double z_offset,
             bool track_clearance) {
  std::vector<std::vector<int>> ring_ids;
  for (int j = 0; j <= bands; ++j) {
    const double lat = lat0 + (lat1 - lat0) * j / bands;
    std::vector<int> ids;
    if (std::abs(std::abs(lat) - M_PI / 2) < 1e-12) {
      ids.push_back(static_cast<int>(m.local.size()));
      m.local.emplace_back(0, 0, (lat > 0 ? 1.0 : -1.0) + z_offset);
    } else {
      for (int k = 0; k < n; ++k) {
        const double th = 2 * M_PI * k / n;
        ids.push_back(static_cast<int>(m.local.size()));
        m.local.emplace_back(std::cos(lat) * std::cos(th), std::cos(lat) * std::sin(th),
                             std::sin(lat) + z_offset);
      }
    }
    ring_ids.push_back(std::move(ids));
  }
  const std::size_t first_tri = m.tris.size();
  for (int j = 0; j < bands; ++j) {
    const auto& lo = ring_ids[j];
    const auto& hi = ring_ids[j + 1];
    // Orientation: rings go upward in latitude; keep triangles CCW seen from outside.
    for (int k = 0; k < n; ++k) {
      const int k1 = (k + 1) % n;
      if (lo.size() == 1) {
        m.tris.emplace_back(lo[0], hi[k1], hi[k]);
      } else if (hi.size() == 1) {
        m.tris.emplace_back(lo[k], lo[k1], hi[0]);
      } else {
        m.tris.emplace_back(lo[k], lo[k1], hi[k1]);
        m.tris.emplace_back(lo[k], hi[k1], hi[k]);
      }
    }
  }
  if (!track_clearance) return;
  // Vertices lie on the unit sphere about (0, 0, z_offset): the triangle's plane is at
  // sqrt(1 - rho^2) from that centre (the foot of the perpendicular is the circumcentre),
  // so no point of the triangle is closer.
  for (std::size_t t = first_tri; t < m.tris.size(); ++t) {
    const auto& tri = m.tris[t];
    const double rho = circumradius(m.local[tri[0]], m.local[tri[1]], m.local[tri[2]]);
    m.min_clearance = std::min(m.min_clearance, std::sqrt(std::max(0.0, 1 - rho * rho)));
  }
}

void emit(const RoundMesh& m, double scale_radial, double half_len, const Eigen::Vector3d& centre,
          const Frame& f, Triangles* out) {
  const int base = static_cast<int>(out->vertices.size());
  for (const auto& p : m.local) {
    // z beyond +-1 belongs to a cap shifted by half_len (capsule); scale only the round part.
    double z = p.z();
    double shift = 0;
    if (half_len > 0) {
      shift = z > 0.5 ? half_len : (z < -0.5 ? -half_len : 0);
      z -= z > 0.5 ? 1.0 : (z < -0.5 ? -1.0 : 0.0);
    }
    const Eigen::Vector3d q(p.x() * scale_radial, p.y() * scale_radial, z * scale_radial + shift);
    out->vertices.push_back(centre + q.x() * f.u + q.y() * f.v + q.z() * f.w);
  }
  for (const auto& t : m.tris) out->triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
}

void check(const TessellationOptions& o) {
  if (o.segments < 3)
    throw ConfigError("tessellation: segments must be >= 3 (got " + std::to_string(o.segments) +
                      ")");
  if (o.rings < 2)
    throw ConfigError("tessellation: rings must be >= 2 (got " + std::to_string(o.rings) + ")");
}

double cylinder(const Cylinder& c, int n, Triangles* out) {
  const Frame f = frame_of(c.axis);
  const double R = c.radius_m / std::cos(M_PI / n);  // faces tangent to the true circle
  const Eigen::Vector3d lo = c.center - 0.5 * c.height_m * f.w,
                        hi = c.center + 0.5 * c.height_m * f.w;
  if (out != nullptr) {
    const int base = static_cast<int>(out->vertices.size());
    // Vertices at the half-angles so face k is tangent at angle 2 pi k / n.
    for (int k = 0; k < n; ++k) {
      const double th = 2 * M_PI * (k + 0.5) / n;
      const Eigen::Vector3d radial = R * (std::cos(th) * f.u + std::sin(th) * f.v);
      out->vertices.push_back(lo + radial);
      out->vertices.push_back(hi + radial);
    }
    const int c_lo = base + 2 * n, c_hi = base + 2 * n + 1;
    out->vertices.push_back(lo);
    out->vertices.push_back(hi);
    // Emitted so that consecutive triangles share an edge (a, b, c), (a, c, d): a
    // renderer may pair them into quads.
    auto ring = [&](int k) { return base + 2 * (k % n); };  // bottom ring; +1 = top ring
    for (int k = 0; k < n; ++k) {
      const int a = ring(k), b = ring(k + 1);
      out->triangles.emplace_back(a, b, b + 1);
      out->triangles.emplace_back(a, b + 1, a + 1);
    }
    for (int k = n - 1; k >= 0; --k) out->triangles.emplace_back(c_lo, ring(k + 1), ring(k));
    for (int k = 0; k < n; ++k) out->triangles.emplace_back(c_hi, ring(k) + 1, ring(k + 1) + 1);
  }
  return R - c.radius_m;
}

double round_shape(const Eigen::Vector3d& centre, const Eigen::Vector3d& axis, double radius,
                   double half_len, const TessellationOptions& o, Triangles* out) {
  RoundMesh m;
  const int n = o.segments;
  if (half_len <= 0) {
    add_cap(m, n, o.rings, -M_PI / 2, M_PI / 2, 0.0, true);
  } else {
    // Capsule: two hemispheres (local z +-1 marks which cap; emit() shifts them by
    // +-half_len) joined by a prism between their equators.
    const int half_rings = std::max(1, o.rings / 2);
    add_cap(m, n, half_rings, 0, M_PI / 2, 1.0, true);  // top cap about z = +1
    const std::size_t top_equator = 0;                  // its first ring
    const std::size_t bottom_start = m.local.size();
    add_cap(m, n, half_rings, -M_PI / 2, 0, -1.0, true);  // bottom cap about z = -1
    const std::size_t bottom_equator = m.local.size() - static_cast<std::size_t>(n);
    for (int k = 0; k < n; ++k) {
      const int k1 = (k + 1) % n;
      const int a = static_cast<int>(bottom_equator) + k, b = static_cast<int>(bottom_equator) + k1;
      const int c = static_cast<int>(top_equator) + k, d = static_cast<int>(top_equator) + k1;
      m.tris.emplace_back(a, b, d);
      m.tris.emplace_back(a, d, c);
    }
    (void)bottom_start;
    // Prism faces between equator vertices on the unit circle: distance to the axis
    // >= cos(pi / n).
    m.min_clearance = std::min(m.min_clearance, std::cos(M_PI / n));
  }
  const double R = radius / m.min_clearance;
  if (out != nullptr) emit(m, R, half_len, centre, frame_of(axis), out);
  return R - radius;
}

}  // namespace

double tessellate(const Shape& shape, const TessellationOptions& options, Triangles* out) {
  check(options);
  struct Visit {
    const TessellationOptions& o;
    Triangles* out;
    double operator()(const Cylinder& c) const { return cylinder(c, o.segments, out); }
    double operator()(const Sphere& s) const {
      return round_shape(s.center, Eigen::Vector3d::UnitZ(), s.radius_m, 0, o, out);
    }
    double operator()(const Capsule& c) const {
      const Eigen::Vector3d d = c.b - c.a;
      if (d.norm() < 1e-12)
        return round_shape(c.a, Eigen::Vector3d::UnitZ(), c.radius_m, 0, o, out);
      return round_shape(0.5 * (c.a + c.b), d, c.radius_m, 0.5 * d.norm(), o, out);
    }
    double operator()(const Box& b) const {
      if (out == nullptr) return 0;
      const int base = static_cast<int>(out->vertices.size());
      const Eigen::Matrix3d R = b.orientation.normalized().toRotationMatrix();
      for (int i = 0; i < 8; ++i) {
        const Eigen::Vector3d corner((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5,
                                     (i & 4) ? 0.5 : -0.5);
        out->vertices.push_back(b.center + R * corner.cwiseProduct(b.size_m));
      }
      // Faces as quads of corner indices (bit 0 = x, bit 1 = y, bit 2 = z), CCW outside.
      static const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                      {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
      for (const auto& q : quads) {
        out->triangles.emplace_back(base + q[0], base + q[1], base + q[2]);
        out->triangles.emplace_back(base + q[0], base + q[2], base + q[3]);
      }
      return 0;
    }
    double operator()(const TriangleMesh& m) const {
      if (out == nullptr) return 0;
      const int base = static_cast<int>(out->vertices.size());
      out->vertices.insert(out->vertices.end(), m.vertices.begin(), m.vertices.end());
      for (const auto& t : m.triangles)
        out->triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
      return 0;
    }
  };
  return std::visit(Visit{options, out}, shape);
}

double tessellation_error_bound(const Shape& shape, const TessellationOptions& options) {
  return tessellate(shape, options, nullptr);
}

}  // namespace kestrel::models
