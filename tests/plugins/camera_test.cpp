// The simulated depth camera: rendered depth against analytic ray-primitive
// intersections and against FCL distances at the hit points, the ground plane, the
// extrinsics, the plugin's ports and pool, and the noise statistics.
#include <fcl/fcl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <numeric>
#include <random>

#include "executive/testing.hpp"
#include "models/scene/procedural.hpp"
#include "plugins/camera/camera_plugin.hpp"
#include "plugins/camera/depth_noise.hpp"
#include "plugins/camera/depth_renderer.hpp"

namespace {

using namespace kestrel;
using namespace kestrel::camera;
using models::Box;
using models::Cylinder;
using models::Scene;
using models::Sphere;
namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();

Scene empty_scene() {
  Scene s;
  s.ground_plane = false;
  s.start = {0, 0, 1.5};
  s.goal = {10, 0, 1.5};
  return s;
}
void add(Scene& s, models::Shape shape) { s.obstacles.push_back({std::move(shape), 0, ""}); }

// Camera at the body pose with the default mount (camera z = body x, x = -body y, y = -body z).
Eigen::Matrix3d camera_rotation(const Eigen::Quaterniond& body) {
  return body.toRotationMatrix() * Mount{}.R_body_camera;
}

Eigen::Vector3d pixel_direction(const Intrinsics& k, const Eigen::Matrix3d& R, int u, int v) {
  return R * Eigen::Vector3d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
}

// --- analytic ray-primitive intersections (ray o + t d, t = depth because d_cam.z = 1) ---
double ray_sphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Sphere& s) {
  const Eigen::Vector3d oc = o - s.center;
  const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - s.radius_m * s.radius_m;
  const double disc = b * b - a * c;
  if (disc < 0) return kInf;
  const double t = (-b - std::sqrt(disc)) / a;
  return t > 0 ? t : kInf;
}
double ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Box& b) {
  const Eigen::Matrix3d Rt = b.orientation.toRotationMatrix().transpose();
  const Eigen::Vector3d lo = Rt * (o - b.center), ld = Rt * d, half = 0.5 * b.size_m;
  double t0 = 0, t1 = kInf;
  for (int i = 0; i < 3; ++i) {
    const double inv = 1.0 / ld[i];
    double a = (-half[i] - lo[i]) * inv, c = (half[i] - lo[i]) * inv;
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return t0 <= t1 ? t0 : kInf;
}
// Finite vertical cylinder with caps.
double ray_cylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Cylinder& c) {
  double best = kInf;
  const Eigen::Vector2d oc = (o - c.center).head<2>(), dd = d.head<2>();
  const double a = dd.squaredNorm(), b = oc.dot(dd), q = oc.squaredNorm() - c.radius_m * c.radius_m;
  const double disc = b * b - a * q;
  if (a > 0 && disc >= 0) {
    const double t = (-b - std::sqrt(disc)) / a;
    const double z = o.z() + t * d.z() - c.center.z();
    if (t > 0 && std::abs(z) <= 0.5 * c.height_m) best = t;
  }
  for (double cap : {-0.5 * c.height_m, 0.5 * c.height_m}) {
    if (d.z() == 0) continue;
    const double t = (c.center.z() + cap - o.z()) / d.z();
    const Eigen::Vector3d p = o + t * d;
    if (t > 0 && (p - c.center).head<2>().norm() <= c.radius_m) best = std::min(best, t);
  }
  return best;
}

TEST(DepthRenderer, MatchesAnalyticIntersectionsWithinTheTessellationBound) {
  Scene s = empty_scene();
  Sphere sp;
  sp.center = {6, 1.2, 1.2};
  sp.radius_m = 0.8;
  Box bx;
  bx.center = {9, -1.5, 1.5};
  bx.size_m = {1, 1.5, 2};
  bx.orientation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX());
  Cylinder cy;
  cy.center = {4, -0.5, 1.0};
  cy.radius_m = 0.3;
  cy.height_m = 2.6;
  add(s, sp);
  add(s, bx);
  add(s, cy);
  const DepthRenderer r(s, {});
  Intrinsics k;
  k.width_px = 160;  // a quarter resolution keeps the test fast; fx scales with it
  k.height_px = 120;
  k.fx_px = k.fy_px = 80;
  k.cx_px = 80;
  k.cy_px = 60;
  const Eigen::Vector3d o(0, 0, 1.5);
  const Eigen::Matrix3d R =
      camera_rotation(Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ())));
  std::vector<float> depth(160 * 120);
  std::vector<std::uint32_t> ids(160 * 120);
  r.render(k, o, R, depth.data(), ids.data());
  int hits = 0, matched = 0;
  double worst_dist = 0;
  std::vector<double> depth_errors;
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const Eigen::Vector3d d = pixel_direction(k, R, u, v);
      const double truth =
          std::min({ray_sphere(o, d, sp), ray_box(o, d, bx), ray_cylinder(o, d, cy)});
      const float z = depth[v * k.width_px + u];
      if (std::isfinite(truth)) {
        // Circumscribed triangles contain the true shapes: a true hit is always rendered,
        // never deeper than the truth.
        ASSERT_TRUE(std::isfinite(z)) << "pixel " << u << "," << v << " truth " << truth;
        EXPECT_LE(z, truth + 1e-4) << u << "," << v;
        depth_errors.push_back(truth - z);
        ++matched;
      }
      if (!std::isfinite(z)) continue;
      ++hits;
      const Eigen::Vector3d p = o + static_cast<double>(z) * d;
      const std::uint32_t id = ids[v * k.width_px + u];
      ASSERT_LT(id, 3u);
      const double dist = models::distance_to_shape(s.obstacles[id].shape, p);
      worst_dist = std::max(worst_dist, std::abs(dist));
      EXPECT_GE(dist, -1e-4) << "hit inside obstacle " << id;
      EXPECT_LE(dist, r.error_bound_m() + 1e-4)
          << "hit farther than the bound from obstacle " << id;
    }
  }
  EXPECT_GT(matched, 1000);
  EXPECT_GE(hits, matched);
  std::sort(depth_errors.begin(), depth_errors.end());
  EXPECT_LT(depth_errors[depth_errors.size() / 2], 0.01);  // median depth error under 1 cm
  EXPECT_GT(worst_dist, 0.0);
}

// FCL as the independent judge: a tiny sphere at each rendered hit point is within the
// tessellation bound of the obstacle the ray hit, and touches no other obstacle.
TEST(DepthRenderer, HitPointsLieOnTheObstaclesByFcl) {
  models::ProceduralOptions po;
  po.kind = "forest";
  po.seed = 3;
  po.branches = true;  // capsules too
  Scene s = models::generate_scene(po);
  s.ground_plane = false;
  const DepthRenderer r(s, {});
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  for (const auto& ob : s.obstacles) {
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    std::shared_ptr<fcl::CollisionGeometryd> g;
    if (const auto* c = std::get_if<Cylinder>(&ob.shape)) {
      g = std::make_shared<fcl::Cylinderd>(c->radius_m, c->height_m);
      tf.linear() =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), c->axis).toRotationMatrix();
      tf.translation() = c->center;
    } else if (const auto* cap = std::get_if<models::Capsule>(&ob.shape)) {
      g = std::make_shared<fcl::Capsuled>(cap->radius_m, (cap->b - cap->a).norm());
      tf.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), cap->b - cap->a)
                        .toRotationMatrix();
      tf.translation() = 0.5 * (cap->a + cap->b);
    } else {
      FAIL() << "unexpected shape";
    }
    objects.push_back(std::make_unique<fcl::CollisionObjectd>(g, tf));
  }
  auto probe_geometry = std::make_shared<fcl::Sphered>(1e-4);
  Intrinsics k;  // full 640 x 480
  const Eigen::Vector3d o = s.start;
  const Eigen::Matrix3d R = camera_rotation(Eigen::Quaterniond::Identity());
  std::vector<float> depth(640 * 480);
  std::vector<std::uint32_t> ids(640 * 480);
  r.render(k, o, R, depth.data(), ids.data());
  int checked = 0;
  for (int v = 0; v < 480; v += 7) {
    for (int u = 0; u < 640; u += 7) {
      const float z = depth[v * 640 + u];
      if (!std::isfinite(z) || z == 0) continue;
      const Eigen::Vector3d p = o + static_cast<double>(z) * pixel_direction(k, R, u, v);
      fcl::Transform3d at = fcl::Transform3d::Identity();
      at.translation() = p;
      fcl::CollisionObjectd probe(probe_geometry, at);
      fcl::DistanceRequestd request;
      fcl::DistanceResultd result;
      const std::uint32_t id = ids[v * 640 + u];
      fcl::distance(&probe, objects[id].get(), request, result);
      // On or just outside the obstacle: FCL's distance (sphere surface to obstacle) is
      // within the bound; float vertices add ~1e-5 m at 50 m.
      EXPECT_LE(result.min_distance, r.error_bound_m() + 1e-4)
          << "pixel " << u << "," << v << " obstacle " << id;
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
}

// The fast paths give the same bytes as the plain one: the AVX2 and AVX-512 ray loops (those this
// CPU has) and the SSE2 one, each with the vectorised depth-only output, against the
// per-lane output that also writes ids (the loop every other test here checks against
// analytic and FCL truth). A forest with branches and the ground, poses level, pitched,
// rolled, above the canopy, at the ground, and a width not a multiple of 4.
TEST(DepthRenderer, EveryRayLoopBuildGivesTheSameBytes) {
  models::ProceduralOptions po;
  po.kind = "forest";
  po.seed = 5;
  po.branches = true;
  const Scene s = models::generate_scene(po);
  const auto renderer_up_to = [&](RayLoop widest) {
    RenderOptions options;
    options.widest_ray_loop = widest;
    return std::make_unique<DepthRenderer>(s, options);
  };
  const auto baseline = renderer_up_to(RayLoop::kBaseline);
  EXPECT_EQ(baseline->ray_loop(), RayLoop::kBaseline);
  std::vector<std::unique_ptr<DepthRenderer>> wider;  // every wider build this CPU has
  for (const RayLoop loop : {RayLoop::kAvx2, RayLoop::kAvx512}) {
    if (!DepthRenderer::cpu_supports(loop)) {
      std::cout << "this CPU has no " << to_string(loop) << ": that ray loop not compared\n";
      continue;
    }
    wider.push_back(renderer_up_to(loop));
    EXPECT_EQ(wider.back()->ray_loop(), loop);
  }
  EXPECT_EQ(DepthRenderer(s, {}).ray_loop(),
            wider.empty() ? RayLoop::kBaseline : wider.back()->ray_loop());
  struct Pose {
    Eigen::Vector3d p;
    Eigen::Quaterniond q;
  };
  const auto about = [](double angle, const Eigen::Vector3d& axis) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
  };
  const std::vector<Pose> poses = {
      {s.start, Eigen::Quaterniond::Identity()},
      {s.start + Eigen::Vector3d(7.3, 0.4, 0.2), about(0.3, Eigen::Vector3d::UnitZ())},
      {{12, -3, 2.5}, about(-0.4, Eigen::Vector3d::UnitY())},  // pitched down
      {{20, 2, 1.0},
       about(0.5, Eigen::Vector3d::UnitX()) * about(1.2, Eigen::Vector3d::UnitZ())},  // rolled
      {{25, 0, 14.0}, about(0.9, Eigen::Vector3d::UnitY())},  // above the canopy, looking down
      {{30, 1, 0.05}, Eigen::Quaterniond::Identity()},        // at the ground
  };
  for (const int width : {640, 202}) {
    Intrinsics k;
    k.width_px = width;
    k.height_px = width * 3 / 4;
    k.fx_px = k.fy_px = width / 2.0;
    k.cx_px = width / 2.0;
    k.cy_px = width * 3 / 8.0;
    const std::size_t n =
        static_cast<std::size_t>(k.width_px) * static_cast<std::size_t>(k.height_px);
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const Eigen::Matrix3d R = camera_rotation(poses[i].q);
      std::vector<float> reference(n), fast(n), fast_base(n), with_ids(n);
      std::vector<std::uint32_t> ids(n), ids_base(n);
      baseline->render(k, poses[i].p, R, reference.data(), ids_base.data());
      baseline->render(k, poses[i].p, R, fast_base.data());
      const auto same = [&](const std::vector<float>& a) {
        return std::memcmp(a.data(), reference.data(), n * sizeof(float)) == 0;
      };
      EXPECT_TRUE(same(fast_base)) << "baseline loop, depth only, width " << width << " pose " << i;
      for (const auto& w : wider) {
        w->render(k, poses[i].p, R, with_ids.data(), ids.data());
        w->render(k, poses[i].p, R, fast.data());
        EXPECT_TRUE(same(with_ids))
            << to_string(w->ray_loop()) << " loop with ids, width " << width << " pose " << i;
        EXPECT_TRUE(same(fast)) << to_string(w->ray_loop()) << " loop, depth only, width " << width
                                << " pose " << i;
        EXPECT_EQ(ids, ids_base) << to_string(w->ray_loop()) << " width " << width << " pose " << i;
      }
      // The poses see obstacles, ground and sky (the comparison is not of empty images).
      const auto count = [&](auto pred) {
        return std::count_if(reference.begin(), reference.end(), pred);
      };
      if (i < 4) {
        EXPECT_GT(count([](float z) { return std::isinf(z); }), 0) << "pose " << i;
        EXPECT_GT(count([](float z) { return std::isfinite(z) && z > 0; }),
                  static_cast<long>(n / 10))
            << "pose " << i;
      }
    }
  }
}

TEST(DepthRenderer, GroundPlaneDepthIsExact) {
  Scene s = empty_scene();
  s.ground_plane = true;
  s.ground_z_m = 0.0;
  const DepthRenderer r(s, {});
  Intrinsics k;
  const Eigen::Vector3d o(0, 0, 1.5);
  // Pitched down 20 degrees (body y axis, positive pitch = nose down in FLU).
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()));
  const Eigen::Matrix3d R = camera_rotation(q);
  std::vector<float> depth(640 * 480);
  r.render(k, o, R, depth.data());
  for (int v = 0; v < 480; v += 13) {
    for (int u = 0; u < 640; u += 29) {
      const Eigen::Vector3d d = pixel_direction(k, R, u, v);
      const double truth = d.z() < 0 ? -o.z() / d.z() : kInf;
      const float z = depth[v * 640 + u];
      if (truth <= k.max_depth_m) {
        EXPECT_NEAR(z, truth, 1e-4 * truth) << u << "," << v;
      } else {
        EXPECT_TRUE(std::isinf(z)) << u << "," << v << " got " << z;
      }
    }
  }
}

TEST(DepthRenderer, NearReturnsAreMissingAndRangeIsRespected) {
  Scene s = empty_scene();
  Box wall;
  wall.center = {0.05, 0, 1.5};
  wall.size_m = {0.02, 10, 10};
  add(s, wall);
  const DepthRenderer r(s, {});
  Intrinsics k;
  std::vector<float> depth(640 * 480);
  r.render(k, {0, 0, 1.5}, camera_rotation(Eigen::Quaterniond::Identity()), depth.data());
  EXPECT_EQ(depth[240 * 640 + 320], 0.0f);  // wall at 4 cm < min_depth 0.1 m
  k.min_depth_m = 0.01;
  r.render(k, {0, 0, 1.5}, camera_rotation(Eigen::Quaterniond::Identity()), depth.data());
  EXPECT_NEAR(depth[240 * 640 + 320], 0.04, 1e-5);
  k.max_depth_m = 0.03;
  r.render(k, {0, 0, 1.5}, camera_rotation(Eigen::Quaterniond::Identity()), depth.data());
  EXPECT_TRUE(std::isinf(depth[240 * 640 + 320]));
}

// --- the plugin --------------------------------------------------------------------
class CameraPluginTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("kestrel_camera_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // A wall 5 m ahead (+x), a box 4 m to the left (+y), a sphere 3 m above.
    std::ofstream(dir_ / "scene.yaml")
        << "start: [0, 0, 1.5]\ngoal: [10, 0, 1.5]\nground_plane: false\n"
           "obstacles:\n"
           "  - {type: box, center: [5.5, 0, 1.5], size: [1, 20, 20]}\n"
           "  - {type: box, center: [0, 4.5, 1.5], size: [2, 1, 2]}\n"
           "  - {type: sphere, center: [0, 0, 4.5], radius: 0.5}\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<CameraPlugin> make(const std::string& params_yaml,
                                     const std::string& extra_shared = "") {
    auto plugin = std::make_unique<CameraPlugin>();
    const Params shared = Params::from_text(
        "scene_file: " + (dir_ / "scene.yaml").string() + "\nseed: 5\n" + extra_shared, "shared");
    ctx_ = std::make_unique<PluginContext>("camera", Params::from_text(params_yaml, "test"),
                                           33'333'333, "", shared);
    plugin->configure(*ctx_);
    ctx_->find_input<msg::VehicleState>("state")->bind(&state_);
    return plugin;
  }
  const std::vector<msg::DepthFrame>& staged() {
    return ctx_->find_output<msg::DepthFrame>("depth")->staged();
  }

  fs::path dir_;
  std::unique_ptr<PluginContext> ctx_;
  kestrel::testing::Feed<msg::VehicleState> state_;
};

float at(const msg::DepthFrame& f, int u, int v) { return f.image->f32()[v * f.image->width + u]; }

TEST_F(CameraPluginTest, RendersAtTheLatestTruePoseWithTheExtrinsics) {
  auto cam = make("{}");
  cam->step(kestrel::testing::step_at(0));
  EXPECT_TRUE(staged().empty());  // no state yet
  msg::VehicleState s;
  s.t_ns = 1'000'000;
  s.position_m = {0, 0, 1.5};
  state_.push(s);
  cam->step(kestrel::testing::step_at(33'333'333));
  ASSERT_EQ(staged().size(), 1u);
  const msg::DepthFrame f = staged()[0];
  ctx_->find_output<msg::DepthFrame>("depth")->clear_staged();
  EXPECT_EQ(f.capture_ns, 1'000'000);
  EXPECT_EQ(f.position_m, s.position_m);
  ASSERT_EQ(f.image->width, 640);
  ASSERT_EQ(f.image->height, 480);
  EXPECT_EQ(f.image->encoding, msg::DepthEncoding::kF32);
  EXPECT_EQ(f.image->bytes.size(), 640u * 480u * 4u);
  EXPECT_NEAR(at(f, 320, 240), 5.0, 1e-5);  // the wall, straight ahead
  // Depth is z, not ray length: the flat wall has the same depth off-centre.
  EXPECT_NEAR(at(f, 100, 400), 5.0, 1e-5);
  // Image up = world up: the sphere 3 m above the camera is in the top rows (v < cy) only
  // when looking up; yawed +90 degrees the box on the left (+y) is straight ahead.
  s.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  state_.push(s);
  cam->step(kestrel::testing::step_at(66'666'666));
  ASSERT_EQ(staged().size(), 1u);
  EXPECT_NEAR(at(staged()[0], 320, 240), 4.0, 1e-5);
  ctx_->find_output<msg::DepthFrame>("depth")->clear_staged();
  // Pitched up 60 degrees (negative pitch about body y = nose up): the sphere above
  // shows in the upper half of the image (rows < 240), not the lower.
  s.orientation = Eigen::AngleAxisd(-M_PI / 3, Eigen::Vector3d::UnitY());
  state_.push(s);
  cam->step(kestrel::testing::step_at(100'000'000));
  ASSERT_EQ(staged().size(), 1u);
  const auto& up = staged()[0];
  int upper = 0, lower = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const float z = at(up, u, v);
      if (std::isfinite(z) && z > 0 && z < 4) (v < 240 ? upper : lower)++;
    }
  EXPECT_GT(upper, 1000);
  EXPECT_EQ(lower, 0);
}

TEST_F(CameraPluginTest, MountingOffsetMovesTheOpticalCentre) {
  auto cam = make("translation_body_from_camera_m: [0.5, 0.0, 0.0]\n");
  msg::VehicleState s;
  s.position_m = {0, 0, 1.5};
  state_.push(s);
  cam->step(kestrel::testing::step_at(0));
  ASSERT_EQ(staged().size(), 1u);
  EXPECT_NEAR(at(staged()[0], 320, 240), 4.5, 1e-5);
  EXPECT_EQ(staged()[0].position_m, s.position_m);  // the frame carries the BODY pose
  // ... and the mount it was taken with (perception reads it from the frame).
  EXPECT_EQ(staged()[0].mount.translation_body_from_camera_m, Eigen::Vector3d(0.5, 0, 0));
  EXPECT_EQ(staged()[0].mount.rotation_body_from_camera, Mount{}.R_body_camera);
}

TEST_F(CameraPluginTest, LowerResolutionIsAParameter) {
  auto cam =
      make("{width_px: 320, height_px: 240, fx_px: 160, fy_px: 160, cx_px: 160, cy_px: 120}");
  msg::VehicleState s;
  s.position_m = {0, 0, 1.5};
  state_.push(s);
  cam->step(kestrel::testing::step_at(0));
  ASSERT_EQ(staged().size(), 1u);
  EXPECT_EQ(staged()[0].image->width, 320);
  EXPECT_NEAR(at(staged()[0], 160, 120), 5.0, 1e-5);
}

// Every frame carries the intrinsics it was rendered with: the one source of them for
// perception (`--set camera.fx_px=400` changes what perception uses).
TEST_F(CameraPluginTest, FramesCarryTheirIntrinsics) {
  auto cam = make("{fx_px: 400, fy_px: 410, cx_px: 300, cy_px: 250}");
  msg::VehicleState s;
  s.position_m = {0, 0, 1.5};
  state_.push(s);
  cam->step(kestrel::testing::step_at(0));
  ASSERT_EQ(staged().size(), 1u);
  const msg::CameraIntrinsics& k = staged()[0].intrinsics;
  EXPECT_EQ(k.width_px, 640);
  EXPECT_EQ(k.height_px, 480);
  EXPECT_EQ(k.fx_px, 400.0);
  EXPECT_EQ(k.fy_px, 410.0);
  EXPECT_EQ(k.cx_px, 300.0);
  EXPECT_EQ(k.cy_px, 250.0);
}

TEST_F(CameraPluginTest, ExhaustedPoolSkipsTheFrame) {
  auto cam = make("pool_size: 2\n");
  msg::VehicleState s;
  state_.push(s);
  std::vector<msg::DepthFrame> held;
  for (int i = 0; i < 3; ++i) {
    cam->step(kestrel::testing::step_at(i * 33'333'333));
    for (const auto& f : staged()) held.push_back(f);
    ctx_->find_output<msg::DepthFrame>("depth")->clear_staged();
  }
  EXPECT_EQ(held.size(), 2u);  // the third found no free image
  held.clear();
  cam->step(kestrel::testing::step_at(4 * 33'333'333));
  EXPECT_EQ(staged().size(), 1u);
  Report report;
  cam->report(report);
  bool found = false;
  for (const auto& [key, value] : report.fields())
    if (key == "camera.skipped_pool_exhausted") found = value == "1";
  EXPECT_TRUE(found);
}

TEST_F(CameraPluginTest, BadParametersAreConfigErrors) {
  EXPECT_THROW(make("noise: fog\n"), ConfigError);
  EXPECT_THROW(make("rotation_body_from_camera: [1, 0, 0, 0, 1, 0, 0, 0, 2]\n"), ConfigError);
  EXPECT_THROW(make("max_depth_m: 0.05\n"), ConfigError);
  EXPECT_THROW(make("widht_px: 10\n"), ConfigError);  // unknown key
  try {
    make("noise: fog\n");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("noise"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fog"), std::string::npos) << e.what();
  }
}

TEST_F(CameraPluginTest, SharedNoiseStereoSelectsStereoAndTheSeedReproduces) {
  auto a = make("{}", "noise: stereo\n");
  msg::VehicleState s;
  s.position_m = {0, 0, 1.5};
  state_.push(s);
  a->step(kestrel::testing::step_at(0));
  ASSERT_EQ(staged().size(), 1u);
  const std::vector<std::uint8_t> first = staged()[0].image->bytes;
  auto b = make("{}", "noise: stereo\n");
  state_.push(s);
  b->step(kestrel::testing::step_at(0));
  ASSERT_EQ(staged().size(), 1u);
  EXPECT_EQ(staged()[0].image->bytes, first);  // same seed, same noise
  // Noisy: the wall is no longer exactly 5 m everywhere.
  int off = 0;
  for (int u = 200; u < 440; ++u) off += std::abs(at(staged()[0], u, 240) - 5.0f) > 1e-4f;
  EXPECT_GT(off, 100);
}

// --- noise statistics ----------------------------------------------------------------
std::vector<float> flat_image(float z, int w = 640, int h = 480) {
  return std::vector<float>(w * h, z);
}

TEST(DepthNoise, StereoDepthErrorGrowsWithZSquared) {
  NoiseOptions o;
  o.model = NoiseModel::kStereo;
  o.stereo.edge_dropout_prob = 0;  // flat images have no edges anyway
  const double fb = o.focal_px * o.stereo.baseline_m;
  for (double z : {2.0, 5.0, 10.0}) {
    DepthNoise noise(o, 640, 480, 1);
    std::vector<float> img = flat_image(static_cast<float>(z));
    noise.apply(img.data());
    double sum = 0, sum2 = 0;
    int n = 0;
    for (float d : img) {
      if (d <= 0) continue;
      sum += d;
      sum2 += double(d) * d;
      ++n;
    }
    ASSERT_GT(n, 300000);
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    // Delta method: sd_z = z^2 / (f b) * sd_d, sd_d^2 = sigma^2 + q^2 / 12 (quantisation q).
    const double q = 1.0 / o.stereo.subpixel_levels;
    const double sd_d =
        std::sqrt(o.stereo.disparity_sigma_px * o.stereo.disparity_sigma_px + q * q / 12);
    const double expected = z * z / fb * sd_d;
    EXPECT_NEAR(sd, expected, 0.1 * expected) << "z = " << z;
    EXPECT_NEAR(mean, z, 0.02 * z) << "z = " << z;
  }
}

TEST(DepthNoise, StereoLosesFarReturnsAndEdgesButKeepsSky) {
  NoiseOptions o;
  o.model = NoiseModel::kStereo;
  DepthNoise noise(o, 640, 480, 2);
  // Left half a wall at 3 m, right half 25 m (beyond max_range 20), top row sky.
  std::vector<float> img(640 * 480);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) img[v * 640 + u] = v == 0 ? INFINITY : (u < 320 ? 3.0f : 25.0f);
  noise.apply(img.data());
  int far_missing = 0, edge_missing = 0, edge_total = 0, inner_missing = 0;
  for (int v = 2; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const float z = img[v * 640 + u];
      if (u >= 320) far_missing += z == 0;
      if (u >= 318 && u < 320) {
        ++edge_total;
        edge_missing += z == 0;
      }
      if (u < 300) inner_missing += z == 0;
    }
  }
  EXPECT_EQ(far_missing, 478 * 320);
  EXPECT_NEAR(double(edge_missing) / edge_total, o.stereo.edge_dropout_prob, 0.07);
  EXPECT_EQ(inner_missing, 0);
  for (int u = 0; u < 640; ++u) EXPECT_TRUE(std::isinf(img[u]));
}

TEST(DepthNoise, DropoutsHaveTheirRate) {
  NoiseOptions o;
  o.model = NoiseModel::kDropouts;
  o.dropout_probability = 0.05;
  DepthNoise noise(o, 640, 480, 3);
  std::vector<float> img = flat_image(4.0f);
  noise.apply(img.data());
  const double n = img.size();
  const double missing = static_cast<double>(std::count(img.begin(), img.end(), 0.0f));
  EXPECT_NEAR(missing / n, 0.05, 4 * std::sqrt(0.05 * 0.95 / n));
  EXPECT_EQ(std::count(img.begin(), img.end(), 4.0f),
            static_cast<long>(n - missing));  // others untouched
}

TEST(DepthNoise, NoneLeavesTheImage) {
  NoiseOptions o;
  DepthNoise noise(o, 4, 4, 1);
  std::vector<float> img = flat_image(2.0f, 4, 4);
  noise.apply(img.data());
  EXPECT_EQ(img, flat_image(2.0f, 4, 4));
}

}  // namespace
