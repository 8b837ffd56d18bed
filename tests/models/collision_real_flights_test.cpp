// The published real flights (UZH-FPV, EuRoC) verified against scenes built around them:
// clean when every obstacle stands clear of the flown path (and the clearance equals brute
// force over every segment), a contact at the right time when one stands on it.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>

#include "models/collision/path_verification.hpp"
#include "models/trajectory/trajectory.hpp"

namespace km = kestrel::models;
using Eigen::Vector3d;

namespace {

km::Obstacle obstacle(const km::Shape& shape) {
  km::Obstacle o;
  o.shape = shape;
  return o;
}

struct Flight {
  std::vector<std::int64_t> t_ns;
  std::vector<Vector3d> p;
  Eigen::AlignedBox3d box;
};

Flight flight_of(const km::Trajectory& t) {
  Flight f;
  for (const auto& s : t.samples) {
    f.t_ns.push_back(s.t_ns);
    f.p.push_back(s.position_m);
    f.box.extend(s.position_m);
  }
  return f;
}

// Eight vertical posts 2 m outside the flight's bounding box, and ground 1 m below it.
km::Scene posts_around(const Eigen::AlignedBox3d& box) {
  km::Scene scene;
  scene.ground_plane = true;
  scene.ground_z_m = box.min().z() - 1.0;
  const Vector3d lo = box.min() - Vector3d(2.5, 2.5, 0), hi = box.max() + Vector3d(2.5, 2.5, 0);
  const Vector3d mid = box.center();
  for (const Vector3d& c :
       {Vector3d(lo.x(), lo.y(), mid.z()), Vector3d(hi.x(), lo.y(), mid.z()),
        Vector3d(lo.x(), hi.y(), mid.z()), Vector3d(hi.x(), hi.y(), mid.z()),
        Vector3d(mid.x(), lo.y(), mid.z()), Vector3d(mid.x(), hi.y(), mid.z()),
        Vector3d(lo.x(), mid.y(), mid.z()), Vector3d(hi.x(), mid.y(), mid.z())}) {
    km::Cylinder post;
    post.center = c;
    post.radius_m = 0.5;
    post.height_m = box.sizes().z() + 4.0;
    scene.obstacles.push_back(obstacle(post));
  }
  return scene;
}

void expect_clean_and_exact(const std::string& path) {
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no data at " << path;
  const Flight f = flight_of(km::load_trajectory(path));
  km::CollisionWorld world(posts_around(f.box));
  const auto r = km::verify_path(world, f.t_ns, f.p, 0.1);
  EXPECT_TRUE(r.clean()) << r.contacts.size() << " contacts";
  ASSERT_TRUE(r.has_minimum);
  EXPECT_NEAR(r.minimum.distance_m, 0.9, 1e-9);  // the ground, 1 m below the lowest sample
  // Brute force: every body against every segment.
  double brute = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < f.p.size(); ++k)
    for (int b = 0; b < world.body_count(); ++b)
      brute = std::min(brute, world.swept_distance(b, f.p[k - 1], f.p[k], 0.1).distance_m);
  EXPECT_NEAR(r.minimum.distance_m, brute, 1e-12);
  EXPECT_LT(r.fcl_queries,
            static_cast<std::int64_t>(f.p.size()) * world.body_count() / 4);  // skipping skips
}

const std::string kData = KESTREL_DATA_DIR;

}  // namespace

TEST(RealFlights, UzhFpvIndoorForward3IsClean) {
  expect_clean_and_exact(kData + "/traj_uzh_fpv/indoor_forward_3_snapdragon_with_gt.txt");
}
TEST(RealFlights, UzhFpvOutdoorForward5IsClean) {
  expect_clean_and_exact(kData + "/traj_uzh_fpv/outdoor_forward_5_snapdragon_with_gt.txt");
}
TEST(RealFlights, EurocV102CsvIsClean) {
  expect_clean_and_exact(kData + "/traj_euroc/V102_groundtruth.csv");
}
TEST(RealFlights, EurocMh04IsClean) {
  expect_clean_and_exact(kData + "/traj_euroc/MH_04_stamped_groundtruth.txt");
}

TEST(RealFlights, SphereOnTheEurocPathIsHitWhenTheVehicleGetsThere) {
  const std::string path = kData + "/traj_euroc/V102_groundtruth.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no data at " << path;
  const Flight f = flight_of(km::load_trajectory(path));
  const std::size_t k = f.p.size() / 3;
  km::Scene scene = posts_around(f.box);
  km::Sphere ball;
  ball.center = f.p[k];
  ball.radius_m = 0.05;
  scene.obstacles.push_back(obstacle(ball));
  km::CollisionWorld world(scene);
  const auto r = km::verify_path(world, f.t_ns, f.p, 0.1);
  ASSERT_FALSE(r.clean());
  // The first contact is the ball, no later than the sample at its centre, and the
  // vehicle centre is then 0.15 m from the ball's centre.
  bool found = false;
  for (const auto& c : r.contacts) {
    if (c.first_body != 8) continue;
    found = true;
    EXPECT_LE(c.begin.sample, static_cast<std::int64_t>(k));
    EXPECT_NEAR((c.begin.position_m - ball.center).norm(), 0.15, 1e-6);
    EXPECT_NEAR(c.deepest_m, -0.15, 2e-3);  // sampled at 200 Hz, the centre lies on a sample
    break;
  }
  EXPECT_TRUE(found);
}
