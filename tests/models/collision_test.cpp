// The FCL collision world, the clearance sweep and the path verification: analytic
// clearances beside and through exact primitives, tunnelling between samples, meshes,
// and the sweep's skipping checked against brute force over every body and segment.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "executive/base/error.hpp"
#include "models/collision/clearance_sweep.hpp"
#include "models/collision/collision_world.hpp"
#include "models/collision/path_verification.hpp"

namespace km = kestrel::models;
using Eigen::Vector3d;

namespace {

constexpr double kTol = 1e-6;  // metres: analytic clearances must match to this
constexpr double kR = 0.1;     // vehicle radius

km::Obstacle obstacle(const km::Shape& shape) {
  km::Obstacle o;
  o.shape = shape;
  return o;
}

km::Scene scene_of(std::vector<km::Shape> shapes, bool ground = false) {
  km::Scene s;
  s.ground_plane = ground;
  for (auto& shape : shapes) s.obstacles.push_back(obstacle(shape));
  return s;
}

// A straight line from `from` to `to` sampled every `step_m`, at 1 m/s.
struct Line {
  std::vector<std::int64_t> t_ns;
  std::vector<Vector3d> p;
};
Line line(const Vector3d& from, const Vector3d& to, double step_m) {
  Line l;
  const double length = (to - from).norm();
  const int n = static_cast<int>(std::ceil(length / step_m));
  for (int i = 0; i <= n; ++i) {
    const double s = std::min(length, i * step_m);
    l.p.push_back(from + (to - from) * (s / length));
    l.t_ns.push_back(static_cast<std::int64_t>(std::llround(s * 1e9)));
  }
  return l;
}

km::PathVerification verify(const km::Scene& scene, const Line& l, double radius = kR) {
  km::CollisionWorld world(scene);
  return km::verify_path(world, l.t_ns, l.p, radius);
}

km::Cylinder cylinder(Vector3d c, double r, double h, Vector3d axis = Vector3d::UnitZ()) {
  km::Cylinder cyl;
  cyl.center = c;
  cyl.radius_m = r;
  cyl.height_m = h;
  cyl.axis = axis;
  return cyl;
}

// Unit cube [-0.5, 0.5]^3 scaled by `size` at `c`, as 12 triangles.
km::TriangleMesh cube_mesh(Vector3d c, double size) {
  km::TriangleMesh m;
  m.path = "cube.obj";
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(
        c + size * Vector3d((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5));
  const int t[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                        {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
  for (const auto& tri : t) m.triangles.emplace_back(tri[0], tri[1], tri[2]);
  return m;
}

}  // namespace

// ---- beside primitives: the exact clearance, where it happens --------------------------

TEST(CollisionVerify, PathBesideVerticalCylinderHasAnalyticClearance) {
  // Axis x = y = 0; the path runs along y at x = 1.3, sampled every 0.37 m so no sample
  // lies at y = 0: the capsule sweep must still find the minimum between samples.
  const auto scene = scene_of({cylinder({0, 0, 2}, 0.5, 4.0)});
  const auto r = verify(scene, line({1.3, -5, 1}, {1.3, 5, 1}, 0.37));
  ASSERT_TRUE(r.has_minimum);
  EXPECT_TRUE(r.clean());
  EXPECT_NEAR(r.minimum.distance_m, 1.3 - 0.5 - kR, kTol);
  EXPECT_NEAR(r.minimum.where.position_m.y(), 0.0, 1e-4);
  EXPECT_NEAR(r.minimum.where.t_rel_s, 5.0, 1e-4);  // 1 m/s from y = -5
  EXPECT_EQ(r.minimum.body, 0);
}

TEST(CollisionVerify, PathBesideHorizontalCylinderUsesItsAxis) {
  // Cylinder along x at z = 3; the path runs along y 1 m above the axis.
  const auto scene = scene_of({cylinder({0, 0, 3}, 0.4, 6.0, Vector3d::UnitX())});
  const auto r = verify(scene, line({0.5, -4, 4}, {0.5, 4, 4}, 0.29));
  EXPECT_NEAR(r.minimum.distance_m, 1.0 - 0.4 - kR, kTol);
  EXPECT_TRUE(r.clean());
}

TEST(CollisionVerify, PathBesideRotatedBoxMeetsItsCorner) {
  // A 2 x 1 x 1 box turned 45 degrees about z: its vertical corner edge reaches
  // x = 5 + 1.5 / sqrt(2); the path runs along y at x = 7.
  km::Box box;
  box.center = {5, 0, 1};
  box.size_m = {2, 1, 1};
  box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 4, Vector3d::UnitZ()));
  const auto r = verify(scene_of({box}), line({7, -3, 1}, {7, 3, 1}, 0.23));
  EXPECT_NEAR(r.minimum.distance_m, 2.0 - 1.5 / std::sqrt(2.0) - kR, kTol);
  EXPECT_NEAR(r.minimum.where.position_m.y(), 0.5 / std::sqrt(2.0), 1e-4);
}

TEST(CollisionVerify, PathBesideSphereAndCapsule) {
  km::Sphere sphere;
  sphere.center = {0, 0, 5};
  sphere.radius_m = 0.7;
  km::Capsule capsule;
  capsule.a = {10, -1, 0};
  capsule.b = {10, 1, 0};  // along y, so the path at z = 5 above it sees its side
  capsule.radius_m = 0.3;
  const auto r1 = verify(scene_of({sphere}), line({-3, 0.9, 5.4}, {3, 0.9, 5.4}, 0.31));
  EXPECT_NEAR(r1.minimum.distance_m, std::hypot(0.9, 0.4) - 0.7 - kR, kTol);
  const auto r2 = verify(scene_of({capsule}), line({9, 0.2, 2}, {11, 0.2, 2}, 0.13));
  EXPECT_NEAR(r2.minimum.distance_m, 2.0 - 0.3 - kR, kTol);
}

// ---- through primitives: contact, signed depth, entry and exit instants ----------------

TEST(CollisionVerify, PathThroughCylinderReportsDepthAndContactInterval) {
  // Straight through the axis at 1 m/s from y = -5: the sphere touches at y = -0.6
  // (t = 4.4 s) and leaves at y = +0.6 (t = 5.6 s); deepest signed distance -(R + r).
  const auto scene = scene_of({cylinder({0, 0, 2}, 0.5, 4.0)});
  const auto r = verify(scene, line({0, -5, 1}, {0, 5, 1}, 0.37));
  ASSERT_EQ(r.contacts.size(), 1u);
  const auto& c = r.contacts[0];
  EXPECT_NEAR(c.begin.t_rel_s, 4.4, 1e-6);
  EXPECT_NEAR(c.begin.position_m.y(), -0.6, 1e-6);
  EXPECT_NEAR(c.end.t_rel_s, 5.6, 1e-6);
  EXPECT_EQ(c.first_body, 0);
  EXPECT_NEAR(c.deepest_m, -(0.5 + kR), kTol);
  EXPECT_NEAR(r.minimum.distance_m, -(0.5 + kR), kTol);
}

TEST(CollisionVerify, PathThroughSphereCentreIsDeepestAtTheCentre) {
  km::Sphere sphere;
  sphere.center = {2, 2, 2};
  sphere.radius_m = 0.5;
  const auto r = verify(scene_of({sphere}), line({0, 0, 0}, {4, 4, 4}, 0.41));
  ASSERT_EQ(r.contacts.size(), 1u);
  EXPECT_NEAR(r.minimum.distance_m, -(0.5 + kR), kTol);
  const double entry = 2 * std::sqrt(3.0) - 0.6;  // arc length at first touch (1 m/s)
  EXPECT_NEAR(r.contacts[0].begin.t_rel_s, entry, 1e-6);
}

TEST(CollisionVerify, PathThroughRotatedBoxAndCapsuleHasTheirDepths) {
  // Box 1 x 2 x 3 turned 30 degrees about z, crossed through its centre: the centre is
  // 0.5 m (half the smallest edge) inside, so the deepest clearance is -(0.5 + r).
  km::Box box;
  box.center = {0, 0, 2};
  box.size_m = {1, 2, 3};
  box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 6, Vector3d::UnitZ()));
  const auto rb = verify(scene_of({box}), line({-3, 0, 2}, {3, 0, 2}, 0.25));
  ASSERT_EQ(rb.contacts.size(), 1u);
  EXPECT_NEAR(rb.minimum.distance_m, -(0.5 + kR), kTol);
  // A capsule obstacle (radius 0.4) crossed 0.1 m off its axis: -(0.4 - 0.1 + r).
  km::Capsule cap;
  cap.a = {0, -2, 1};
  cap.b = {0, 2, 1};
  cap.radius_m = 0.4;
  const auto rc = verify(scene_of({cap}), line({-3, 0.5, 1.1}, {3, 0.5, 1.1}, 0.37));
  ASSERT_EQ(rc.contacts.size(), 1u);
  EXPECT_NEAR(rc.minimum.distance_m, -(0.4 - 0.1 + kR), kTol);
  EXPECT_NEAR(rc.contacts[0].begin.position_m.x(), -std::sqrt(0.5 * 0.5 - 0.1 * 0.1), 1e-6);
}

TEST(CollisionVerify, StartingInsideAnObstacleIsContactFromTheFirstSample) {
  km::Sphere sphere;
  sphere.center = {0, 0, 2};
  sphere.radius_m = 1.0;
  const auto r = verify(scene_of({sphere}), line({0, 0, 2}, {3, 0, 2}, 0.2));
  ASSERT_EQ(r.contacts.size(), 1u);
  EXPECT_EQ(r.contacts[0].begin.sample, 0);
  EXPECT_NEAR(r.contacts[0].begin.t_rel_s, 0.0, 1e-12);
  EXPECT_NEAR(r.contacts[0].end.t_rel_s, 1.1, 1e-6);
  EXPECT_NEAR(r.minimum.distance_m, -1.1, kTol);
}

TEST(CollisionVerify, TwoSeparateContactsAreTwoIntervals) {
  const auto scene = scene_of({cylinder({0, 0, 2}, 0.5, 4.0), cylinder({0, 4, 2}, 0.5, 4.0)});
  const auto r = verify(scene, line({0, -3, 1}, {0, 7, 1}, 0.1));
  ASSERT_EQ(r.contacts.size(), 2u);
  EXPECT_EQ(r.contacts[0].first_body, 0);
  EXPECT_EQ(r.contacts[1].first_body, 1);
  EXPECT_LT(r.contacts[0].end.t_rel_s, r.contacts[1].begin.t_rel_s);
}

TEST(CollisionVerify, TunnellingThroughThinWallBetweenSamplesIsCaught) {
  // Two samples on either side of a 2 cm wall, both spheres free: only the swept capsule
  // sees the wall.
  km::Box wall;
  wall.center = {0, 0, 2};
  wall.size_m = {0.02, 10, 4};
  km::CollisionWorld world(scene_of({wall}));
  EXPECT_GT(world.swept_distance(0, {-1, 0, 1}, {-1, 0, 1}, kR).distance_m, 0.8);
  EXPECT_GT(world.swept_distance(0, {1, 0, 1}, {1, 0, 1}, kR).distance_m, 0.8);
  const auto r =
      km::verify_path(world, {0, 100'000'000}, {Vector3d(-1, 0, 1), Vector3d(1, 0, 1)}, kR);
  ASSERT_EQ(r.contacts.size(), 1u);
  EXPECT_NEAR(r.contacts[0].begin.position_m.x(), -0.01 - kR, 1e-6);
  EXPECT_NEAR(r.contacts[0].begin.t_rel_s, 0.05 * (1 - 0.11), 1e-8);
  EXPECT_NEAR(r.contacts[0].end.position_m.x(), 0.01 + kR, 1e-6);
}

TEST(CollisionVerify, GroundPlaneIsABody) {
  auto scene = scene_of({}, /*ground=*/true);
  scene.ground_z_m = 0.0;
  const auto r = verify(scene, line({0, 0, 2}, {10, 0, 0.05}, 0.5));
  ASSERT_EQ(r.contacts.size(), 1u);
  km::CollisionWorld world(scene);
  EXPECT_STREQ(world.body_kind(r.contacts[0].first_body), "ground");
  EXPECT_EQ(world.body_scene_index(r.contacts[0].first_body), km::kGroundSceneIndex);
  EXPECT_NEAR(r.minimum.distance_m, 0.05 - kR, kTol);
}

TEST(CollisionVerify, EmptySceneHasNoMinimumAndIsClean) {
  const auto r = verify(scene_of({}), line({0, 0, 1}, {1, 0, 1}, 0.5));
  EXPECT_FALSE(r.has_minimum);
  EXPECT_TRUE(r.clean());
  EXPECT_EQ(r.samples, 3);
}

// ---- meshes ------------------------------------------------------------------------------

TEST(CollisionVerify, MeshCubeMatchesTheBoxPrimitive) {
  km::Box box;
  box.center = {3, 0, 1};
  box.size_m = {1, 1, 1};
  for (double offset : {0.3, 0.9, 2.0}) {
    const Line l = line({-2, 0.5 + offset, 1.2}, {8, 0.5 + offset, 1.2}, 0.33);
    const auto as_mesh = verify(scene_of({cube_mesh({3, 0, 1}, 1.0)}), l);
    const auto as_box = verify(scene_of({box}), l);
    EXPECT_NEAR(as_mesh.minimum.distance_m, offset - kR, kTol) << "offset " << offset;
    EXPECT_NEAR(as_box.minimum.distance_m, offset - kR, kTol) << "offset " << offset;
  }
}

TEST(CollisionVerify, PathThroughMeshIsContact) {
  const auto r = verify(scene_of({cube_mesh({3, 0, 1}, 1.0)}), line({0, 0, 1}, {6, 0, 1}, 0.05));
  ASSERT_EQ(r.contacts.size(), 1u);
  EXPECT_NEAR(r.contacts[0].begin.position_m.x(), 2.5 - kR, 1e-6);
  EXPECT_NEAR(r.contacts[0].end.position_m.x(), 3.5 + kR, 1e-6);
  // Inside the closed cube the depth is measured (ray parity), as a lower bound: the
  // shallowest point of the deepest segment (0.05 m samples: -0.55 instead of -0.6).
  EXPECT_LT(r.minimum.distance_m, -0.5);
  EXPECT_GE(r.minimum.distance_m, -0.6 - kTol);
}

TEST(CollisionVerify, OpenMeshIsOnlyASurface) {
  km::TriangleMesh open = cube_mesh({3, 0, 1}, 1.0);
  open.triangles.pop_back();  // one face missing: no inside
  km::CollisionWorld world(scene_of({open}));
  EXPECT_NEAR(world.swept_distance(0, {3, 0, 1}, {3, 0, 1}, kR).distance_m, 0.5 - kR, kTol);
  km::CollisionWorld closed(scene_of({cube_mesh({3, 0, 1}, 1.0)}));
  EXPECT_NEAR(closed.swept_distance(0, {3, 0, 1}, {3, 0, 1}, kR).distance_m, -(0.5 + kR), kTol);
}

TEST(CollisionWorld, RejectsBadGeometryNamingTheObstacle) {
  auto bad = scene_of({cylinder({0, 0, 0}, -1.0, 2.0)});
  bad.obstacles[0].source_line = 12;
  try {
    km::CollisionWorld world(bad);
    FAIL() << "expected ConfigError";
  } catch (const kestrel::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("obstacle 0 (line 12): 'radius_m' must be > 0 (got -1)"),
              std::string::npos)
        << e.what();
  }
}

// ---- the sweep's skipping is exact: brute force over every body and segment ------------

namespace {

km::Scene random_scene(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> xy(-10, 10), radius(0.2, 0.8), unit(-1, 1), z(0.5, 3);
  km::Scene s;
  s.ground_plane = true;
  for (int i = 0; i < n; ++i) {
    const Vector3d c(xy(rng), xy(rng), z(rng));
    switch (i % 4) {
      case 0:
        s.obstacles.push_back(
            obstacle(cylinder(c, radius(rng), 4.0, Vector3d(unit(rng), unit(rng), 2.0))));
        break;
      case 1: {
        km::Box b;
        b.center = c;
        b.size_m = Vector3d(radius(rng), radius(rng), radius(rng)) * 2;
        b.orientation = Eigen::Quaterniond(
            Eigen::AngleAxisd(unit(rng) * M_PI, Vector3d(unit(rng), unit(rng), 1).normalized()));
        s.obstacles.push_back(obstacle(b));
        break;
      }
      case 2: {
        km::Sphere sp;
        sp.center = c;
        sp.radius_m = radius(rng);
        s.obstacles.push_back(obstacle(sp));
        break;
      }
      default: {
        km::Capsule cap;
        cap.a = c;
        cap.b = c + Vector3d(unit(rng), unit(rng), unit(rng));
        cap.radius_m = 0.5 * radius(rng);
        s.obstacles.push_back(obstacle(cap));
      }
    }
  }
  return s;
}

}  // namespace

TEST(ClearanceSweep, MatchesBruteForceOverRandomScenesAndPaths) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    const km::Scene scene = random_scene(rng, 40);
    km::CollisionWorld world(scene);
    // A smooth wandering path at ~5 m/s sampled at 100 Hz.
    std::vector<Vector3d> path;
    Vector3d p(-9, -9, 1.5), v(3, 3, 0);
    std::normal_distribution<double> kick(0.0, 1.0);
    for (int k = 0; k < 400; ++k) {
      path.push_back(p);
      v += 0.3 * Vector3d(kick(rng), kick(rng), 0.3 * kick(rng));
      v = 5.0 * v.normalized();
      p += 0.01 * v;
      p.z() = std::clamp(p.z(), 0.2, 3.0);
    }
    const int closest = 5;
    km::ClearanceSweep sweep(world, kR, closest);
    std::vector<double> brute_best(world.body_count(), std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < path.size(); ++k) {
      const km::SweepStep step = sweep.add_sample(path[k]);
      std::vector<km::SweptDistance> hits(step.contacts, step.contacts + step.contact_count);
      const Vector3d a = k == 0 ? path[0] : path[k - 1];
      int brute_contacts = 0;
      for (int b = 0; b < world.body_count(); ++b) {
        const double d = world.swept_distance(b, a, path[k], kR).distance_m;
        brute_best[b] = std::min(brute_best[b], d);
        if (d <= 0.0) ++brute_contacts;
      }
      ASSERT_EQ(static_cast<int>(hits.size()), brute_contacts) << "sample " << k;
    }
    std::vector<double> sorted = brute_best;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(sweep.closest_size(), closest);
    for (int i = 0; i < closest; ++i) {
      EXPECT_NEAR(sweep.closest(i).distance_m, sorted[i], 1e-12) << "rank " << i;
      EXPECT_NEAR(brute_best[sweep.closest(i).body], sorted[i], 1e-12);
    }
    // Skipping must actually skip: far fewer queries than bodies x samples.
    EXPECT_LT(sweep.queries(), static_cast<std::int64_t>(path.size()) * world.body_count() / 4);
  }
}

TEST(CollisionWorld, BroadphaseSceneDistanceMatchesBruteForce) {
  std::mt19937 rng(7);
  const km::Scene scene = random_scene(rng, 60);
  km::CollisionWorld world(scene);
  std::uniform_real_distribution<double> xy(-10, 10), z(0.0, 3.0), step(-0.3, 0.3);
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3d a(xy(rng), xy(rng), z(rng));
    const Vector3d b = a + Vector3d(step(rng), step(rng), step(rng));
    double brute = std::numeric_limits<double>::infinity();
    for (int body = 0; body < world.body_count(); ++body)
      brute = std::min(brute, world.swept_distance(body, a, b, kR).distance_m);
    const km::SweptDistance d = world.swept_distance_to_scene(a, b, kR);
    EXPECT_NEAR(d.distance_m, brute, 1e-9) << "trial " << trial;
  }
}
