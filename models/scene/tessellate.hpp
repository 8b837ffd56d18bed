#pragma once
// Triangles for every shape of a scene, shared by the depth renderer (Embree) and
// anything else that wants triangles (pictures, FCL meshes).
//
// Curved primitives are tessellated CIRCUMSCRIBED: every point of the triangles lies on
// or outside the true shape, and no farther than `error_bound_m` from its surface. So a
// depth rendered from the triangles is never deeper than the true surface along the
// normal direction, and a hit point is within error_bound_m of the true surface:
//   cylinder, n-sided prism:   error_bound_m = r * (1 / cos(pi / n) - 1)
//                              (n = 16: 1.96 % of r, 5.9 mm for r = 0.3 m)
//   sphere / capsule caps:     UV sphere scaled so every triangle's plane clears the
//                              shape; the bound is computed per shape (3.9 % of r at the
//                              default 16 x 8).
//   box, mesh:                 exact (bound 0).
#include <Eigen/Core>
#include <vector>

#include "models/scene/scene.hpp"

namespace kestrel::models {

struct TessellationOptions {
  int segments = 16;  // around a cylinder / sphere / capsule (>= 3)
  int rings = 8;      // pole to pole of a sphere (>= 2; capsule caps use half each)
};

struct Triangles {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside
};

// Appends the triangles of `shape` to `out`; returns error_bound_m (see above).
double tessellate(const Shape& shape, const TessellationOptions& options, Triangles* out);

// The bound alone (what tessellate() would return).
double tessellation_error_bound(const Shape& shape, const TessellationOptions& options);

}  // namespace kestrel::models
