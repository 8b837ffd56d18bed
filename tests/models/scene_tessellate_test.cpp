// Tessellation: circumscribed (every triangle point on or outside the true shape, within
// the stated bound of its surface), closed surfaces, exact boxes.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "models/scene/tessellate.hpp"

namespace {

using namespace kestrel::models;

// Random points on every triangle: distance_to_shape in [-eps, bound + eps].
void expect_circumscribed(const Shape& shape, const TessellationOptions& o,
                          double expected_bound = -1) {
  Triangles t;
  const double bound = tessellate(shape, o, &t);
  EXPECT_EQ(bound, tessellation_error_bound(shape, o));
  if (expected_bound >= 0) {
    EXPECT_NEAR(bound, expected_bound, 1e-12) << shape_kind(shape);
  }
  ASSERT_FALSE(t.triangles.empty());
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(0, 1);
  double worst_in = 0, worst_out = 0;
  for (const auto& tri : t.triangles) {
    for (int k = 0; k < 20; ++k) {
      double a = u(gen), b = u(gen);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      const Eigen::Vector3d p = t.vertices[tri[0]] + a * (t.vertices[tri[1]] - t.vertices[tri[0]]) +
                                b * (t.vertices[tri[2]] - t.vertices[tri[0]]);
      const double d = distance_to_shape(shape, p);
      worst_in = std::min(worst_in, d);
      worst_out = std::max(worst_out, d);
    }
  }
  EXPECT_GE(worst_in, -1e-12) << shape_kind(shape) << ": a triangle cuts into the shape";
  EXPECT_LE(worst_out, bound + 1e-12) << shape_kind(shape);
  EXPECT_GT(worst_out, 0.5 * bound) << shape_kind(shape) << ": the bound is far from tight";
  // Closed: every edge is shared by exactly two triangles, in opposite directions.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& tri : t.triangles)
    for (int e = 0; e < 3; ++e) ++edges[{tri[e], tri[(e + 1) % 3]}];
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1) << shape_kind(shape) << " edge " << edge.first << "-" << edge.second;
    EXPECT_EQ(edges.count({edge.second, edge.first}), 1u) << shape_kind(shape) << " open edge";
  }
  // Outward winding: the signed volume is positive.
  double volume = 0;
  for (const auto& tri : t.triangles)
    volume += t.vertices[tri[0]].dot(t.vertices[tri[1]].cross(t.vertices[tri[2]])) / 6;
  EXPECT_GT(volume, 0) << shape_kind(shape);
}

TEST(Tessellate, CylinderIsACircumscribedPrismWithTheStatedBound) {
  Cylinder c;
  c.center = {2, -1, 3};
  c.radius_m = 0.3;
  c.height_m = 4;
  c.axis = Eigen::Vector3d(0.3, -0.2, 1).normalized();
  for (int n : {3, 8, 16, 32}) {
    TessellationOptions o;
    o.segments = n;
    expect_circumscribed(c, o, 0.3 * (1 / std::cos(M_PI / n) - 1));
  }
  // The documented number: 16 sides, r = 0.3 m -> 5.9 mm.
  EXPECT_NEAR(tessellation_error_bound(c, {}), 0.0059, 0.0001);
}

TEST(Tessellate, SphereAndCapsuleAreCircumscribed) {
  Sphere s;
  s.center = {1, 2, 3};
  s.radius_m = 0.7;
  Capsule cap;
  cap.a = {0, 0, 0};
  cap.b = {1, 2, 0.5};
  cap.radius_m = 0.2;
  for (int rings : {2, 4, 8, 16}) {
    TessellationOptions o;
    o.rings = rings;
    expect_circumscribed(s, o);
    expect_circumscribed(cap, o);
  }
  // Default 16 x 8: under 4 % of the radius (3.9 %).
  EXPECT_LT(tessellation_error_bound(s, {}), 0.04 * s.radius_m);
  EXPECT_LT(tessellation_error_bound(cap, {}), 0.04 * cap.radius_m);
}

TEST(Tessellate, BoxIsExact) {
  Box b;
  b.center = {1, 1, 1};
  b.size_m = {1, 2, 3};
  b.orientation = Eigen::Quaterniond(0.9, 0.2, 0.1, -0.3).normalized();
  Triangles t;
  EXPECT_EQ(tessellate(b, {}, &t), 0.0);
  EXPECT_EQ(t.triangles.size(), 12u);
  for (const auto& v : t.vertices) EXPECT_NEAR(distance_to_shape(b, v), 0, 1e-12);
  std::mt19937 gen(2);
  std::uniform_real_distribution<double> u(0, 1);
  for (const auto& tri : t.triangles) {
    const Eigen::Vector3d p = (t.vertices[tri[0]] + t.vertices[tri[1]] + t.vertices[tri[2]]) / 3;
    EXPECT_NEAR(distance_to_shape(b, p), 0, 1e-12);
  }
}

TEST(Tessellate, RejectsTooFewSegments) {
  TessellationOptions o;
  o.segments = 2;
  EXPECT_ANY_THROW(tessellation_error_bound(Cylinder{}, o));
}

}  // namespace
