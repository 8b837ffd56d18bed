// The obstacle map answers nearest-point queries exactly as brute force does, over random
// clouds (property tests over printed seeds), and its keyframe bookkeeping follows paper
// IV-2: new keyframe on change, pruning, dropping behind the vehicle, the cap, immutability.
#include "models/obstacle_map/obstacle_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

namespace kestrel::models {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

std::vector<Vector3d> random_cloud(std::mt19937& rng, int n, double half_extent) {
  std::uniform_real_distribution<double> u(-half_extent, half_extent);
  std::vector<Vector3d> cloud(static_cast<std::size_t>(n));
  for (auto& p : cloud) p = Vector3d(u(rng), u(rng), u(rng));
  return cloud;
}

std::vector<double> brute_force_distances(const std::vector<Vector3d>& cloud, const Vector3d& q) {
  std::vector<double> d;
  d.reserve(cloud.size());
  // Same float rounding as the map, which stores float points.
  for (const auto& p : cloud) d.push_back((p.cast<float>().cast<double>() - q).norm());
  std::sort(d.begin(), d.end());
  return d;
}

TEST(ObstacleMap, NearestPointsEqualBruteForceOnRandomClouds) {
  for (unsigned seed = 1; seed <= 12; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    const int sizes[] = {1, 2, 7, 100, 3072};
    const int n = sizes[seed % 5];
    std::printf("NearestPointsEqualBruteForce: seed %u, %d points\n", seed, n);
    const auto obstacles = random_cloud(rng, n, 5.0);
    const auto edges = random_cloud(rng, std::max(1, n / 3), 5.0);
    ObstacleMap map;
    map.build_from_points(obstacles, edges);
    ASSERT_EQ(map.obstacle_point_count(), obstacles.size());
    ASSERT_EQ(map.edge_point_count(), edges.size());
    for (const auto& q : random_cloud(rng, 200, 7.0)) {
      const auto expected = brute_force_distances(obstacles, q);
      for (int m : {1, 3, 16}) {
        Vector3d points[ObstacleMap::kMaxNearest];
        double distances[ObstacleMap::kMaxNearest];
        const int found = map.nearest_obstacles(q, m, points, distances);
        ASSERT_EQ(found, std::min<int>(m, n));
        for (int i = 0; i < found; ++i) {
          EXPECT_NEAR(distances[i], expected[static_cast<std::size_t>(i)], 1e-5)
              << "m " << m << " i " << i;
          EXPECT_NEAR((points[i] - q).norm(), distances[i], 1e-5);
        }
      }
      EXPECT_NEAR(map.nearest_distance(q), expected[0], 1e-5);
      Vector3d edge;
      double edge_distance = 0;
      ASSERT_TRUE(map.nearest_edge(q, &edge, &edge_distance));
      EXPECT_NEAR(edge_distance, brute_force_distances(edges, q)[0], 1e-5);
    }
  }
}

// Clouds full of exact ties (points on an integer lattice, queries on lattice and
// half-lattice points): the answer must be the m smallest by (float squared distance as
// nanoflann computes it, x, y, z), point for point, and the same for every order the
// points come in (each order builds a differently shaped tree) and for the edge tree.
TEST(ObstacleMap, EqualDistancesAreOrderedByCoordinatesWhateverTheTreeLayout) {
  auto squared = [](const Vector3f& a, const Vector3f& b) {  // nanoflann's operation order
    float r = 0.0f;
    for (int i = 0; i < 3; ++i) r += (a[i] - b[i]) * (a[i] - b[i]);
    return r;
  };
  std::vector<Vector3d> lattice;
  for (int x = -4; x <= 4; ++x)
    for (int y = -4; y <= 4; ++y)
      for (int z = -2; z <= 2; ++z) lattice.emplace_back(0.5 * x, 0.5 * y, 0.5 * z);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> cell(-10, 10);
  std::vector<Vector3d> queries;
  for (int i = 0; i < 150; ++i)
    queries.emplace_back(0.25 * cell(rng), 0.25 * cell(rng), 0.25 * cell(rng));
  int ties_resolved = 0;
  for (int order = 0; order < 4; ++order) {
    SCOPED_TRACE("order " + std::to_string(order));
    std::vector<Vector3d> cloud = lattice;
    if (order == 1) std::reverse(cloud.begin(), cloud.end());
    if (order >= 2)
      std::shuffle(cloud.begin(), cloud.end(), std::mt19937(static_cast<unsigned>(order)));
    ObstacleMap map;
    map.build_from_points(cloud, cloud);
    for (const auto& q : queries) {
      const Vector3f qf = q.cast<float>();
      std::vector<Vector3f> expected;
      for (const auto& p : lattice) expected.push_back(p.cast<float>());
      std::sort(expected.begin(), expected.end(), [&](const Vector3f& a, const Vector3f& b) {
        const float da = squared(qf, a), db = squared(qf, b);
        if (da != db) return da < db;
        return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
      });
      for (int m : {1, 3, 16}) {
        Vector3d points[ObstacleMap::kMaxNearest];
        double distances[ObstacleMap::kMaxNearest];
        ASSERT_EQ(map.nearest_obstacles(q, m, points, distances), m);
        for (int i = 0; i < m; ++i)
          ASSERT_EQ(points[i].cast<float>(), expected[static_cast<std::size_t>(i)])
              << "q " << q.transpose() << " m " << m << " i " << i;
        if (squared(qf, expected[static_cast<std::size_t>(m)]) ==
            squared(qf, expected[static_cast<std::size_t>(m - 1)]))
          ++ties_resolved;
      }
      Vector3d edge;
      ASSERT_TRUE(map.nearest_edge(q, &edge));
      ASSERT_EQ(edge.cast<float>(), expected[0]);
    }
  }
  EXPECT_GT(ties_resolved, 200);  // the m-th answer was one of several equidistant points
}

TEST(ObstacleMap, EmptyMapReportsNothingAndInfiniteDistance) {
  ObstacleMap map;
  map.build_from_points({}, {});
  Vector3d p;
  double d = 0;
  EXPECT_EQ(map.nearest_obstacles(Vector3d::Zero(), 3, &p, &d), 0);
  EXPECT_TRUE(std::isinf(map.nearest_distance(Vector3d::Zero())));
  EXPECT_FALSE(map.nearest_edge(Vector3d::Zero(), &p));
  EXPECT_FALSE(map.blind());
  ObstacleMap never_built;  // a default pool slot is a valid empty map too
  EXPECT_TRUE(std::isinf(never_built.nearest_distance(Vector3d::Ones())));
}

TEST(ObstacleMap, CountIsClampedAndBlindIsKept) {
  std::mt19937 rng(7);
  ObstacleMap map;
  map.build_from_points(random_cloud(rng, 50, 1.0), {}, /*blind=*/true);
  EXPECT_TRUE(map.blind());
  Vector3d points[ObstacleMap::kMaxNearest];
  double distances[ObstacleMap::kMaxNearest];
  EXPECT_EQ(map.nearest_obstacles(Vector3d::Zero(), 1000, points, distances),
            ObstacleMap::kMaxNearest);
  EXPECT_EQ(map.nearest_obstacles(Vector3d::Zero(), -1, points, distances), 0);
  for (int i = 1; i < ObstacleMap::kMaxNearest; ++i) EXPECT_LE(distances[i - 1], distances[i]);
}

// Camera at `position` looking along world +x (camera z = world x, x = -world y, y = -world z).
FieldOfView forward_view(const Vector3d& position, double far_m = 20.0) {
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r.col(0) = Vector3d(0, -1, 0);
  r.col(1) = Vector3d(0, 0, -1);
  r.col(2) = Vector3d(1, 0, 0);
  world_from_camera.linear() = r;
  world_from_camera.translation() = position;
  return FieldOfView::from_camera(world_from_camera, 32, 32, 32, 24, 64, 48, 0.1, far_m);
}

TEST(FieldOfView, MarginMatchesSampledFrustumMembership) {
  const FieldOfView fov = forward_view(Vector3d(1, 2, 3));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-10, 25);
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p(u(rng), u(rng) * 0.8, u(rng) * 0.6);
    const Vector3d c = fov.world_from_camera().inverse() * p;
    const bool inside = c.z() >= 0.1 && c.z() <= 20.0 && 32 * c.x() / c.z() + 32 >= -0.5 &&
                        32 * c.x() / c.z() + 32 <= 63.5 && 32 * c.y() / c.z() + 24 >= -0.5 &&
                        32 * c.y() / c.z() + 24 <= 47.5;
    ASSERT_EQ(fov.contains(p), inside) << p.transpose();
    if (inside) {
      // Every point within the margin is inside too (sampled on a small sphere).
      const double margin = fov.inside_margin(p);
      for (int k = 0; k < 6; ++k) {
        Vector3d step = Vector3d::Zero();
        step[k / 2] = (k % 2 ? 1 : -1) * margin * 0.999;
        EXPECT_TRUE(fov.contains(p + step));
      }
    }
  }
  EXPECT_TRUE(FieldOfView().contains(Vector3d(1e9, 0, 0)));
}

// KeyframeBounds: for random keyframes (clouds of several sizes and spreads, cameras in
// and away from them) and random query points, every bound is at most the float squared
// distance nanoflann computes to each of the keyframe's points (so skipping on it never
// loses a point), and within 1e-3 of the exact box / range-shell bound (so it still
// culls). Entries marked skip, empty keyframes and the padding past size() are +inf.
TEST(KeyframeBounds, NeverAboveAPointsDistanceAndCloseToTheBoxAndShell) {
  constexpr int kKeyframes = 37;  // three blocks, the last one partly padding
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::vector<Keyframe> keyframes(kKeyframes);
  KeyframeBounds bounds;
  bounds.reserve(kKeyframes);
  for (int k = 0; k < kKeyframes; ++k) {
    Keyframe& kf = keyframes[static_cast<std::size_t>(k)];
    kf.cloud.reserve(200);
    const Vector3f centre(5 * unit(rng), 5 * unit(rng), unit(rng));
    const float spread = 0.2f + 3.0f * (unit(rng) + 1.0f);
    const int n = k == 5 ? 0 : 1 + (k * 37) % 200;  // keyframe 5 empty
    for (int i = 0; i < n; ++i)
      kf.cloud.push_back(centre + spread * Vector3f(unit(rng), unit(rng), unit(rng)));
    Eigen::Isometry3d camera = Eigen::Isometry3d::Identity();
    camera.translation() =
        (centre + (spread + 2.0f) * Vector3f(unit(rng), unit(rng), unit(rng))).cast<double>();
    kf.fov = FieldOfView::from_camera(camera, 32, 32, 32, 24, 64, 48, 0.1, 20.0);
    float nearest_sq = std::numeric_limits<float>::infinity();  // as the builder computes it
    for (const auto& p : kf.cloud.points())
      nearest_sq = std::min(nearest_sq, (p - camera.translation().cast<float>()).squaredNorm());
    kf.min_range_m = std::sqrt(static_cast<double>(nearest_sq));
    bounds.push_back(kf, k == 9);  // keyframe 9 stands for the current frame's own entry
  }
  ASSERT_EQ(bounds.size(), static_cast<std::size_t>(kKeyframes));
  int culling_shell = 0, culling_box = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // A third of the queries near some camera centre, where the range shell is the bound.
    const Vector3f q = trial % 3 == 0 ? keyframes[static_cast<std::size_t>(trial / 3) % kKeyframes]
                                                .fov.world_from_camera()
                                                .translation()
                                                .cast<float>() +
                                            0.5f * Vector3f(unit(rng), unit(rng), unit(rng))
                                      : Vector3f(12 * unit(rng), 12 * unit(rng), 4 * unit(rng));
    float out[3 * KeyframeBounds::kBlock];
    for (std::size_t block = 0; block < 3; ++block)
      bounds.lower_bounds_sq(q, block, out + block * KeyframeBounds::kBlock);
    for (int k = kKeyframes; k < 3 * KeyframeBounds::kBlock; ++k)
      ASSERT_EQ(out[k], std::numeric_limits<float>::infinity());
    for (int k = 0; k < kKeyframes; ++k) {
      SCOPED_TRACE("keyframe " + std::to_string(k) + ", q " + std::to_string(q.x()) + " " +
                   std::to_string(q.y()) + " " + std::to_string(q.z()));
      const Keyframe& kf = keyframes[static_cast<std::size_t>(k)];
      if (k == 5 || k == 9) {
        ASSERT_EQ(out[k], std::numeric_limits<float>::infinity());
        continue;
      }
      float nearest_sq = std::numeric_limits<float>::infinity();
      for (const auto& p : kf.cloud.points()) {
        float d = 0.0f;  // nanoflann's L2_Simple_Adaptor, operation for operation
        for (int i = 0; i < 3; ++i) d += (q[i] - p[i]) * (q[i] - p[i]);
        nearest_sq = std::min(nearest_sq, d);
      }
      ASSERT_LE(out[k], nearest_sq);
      const double box = std::sqrt(static_cast<double>(kf.cloud.box_distance_sq(q)));
      const double shell =
          kf.min_range_m - (q.cast<double>() - kf.fov.world_from_camera().translation()).norm();
      const double exact = std::max(box, std::max(shell, 0.0));
      ASSERT_GE(std::sqrt(static_cast<double>(out[k])), exact - 1e-3 * (1.0 + exact));
      culling_box += box > 0.5 && box >= shell;
      culling_shell += shell > 0.5 && shell > box;
    }
  }
  // Both parts of the bound are exercised (so dropping either fails the closeness check).
  EXPECT_GT(culling_box, 1000);
  EXPECT_GT(culling_shell, 300);
}

// A builder fed point sets directly (no images): a "frame" is points + where it was seen.
struct Frame {
  std::vector<Vector3f> obstacles;
  std::vector<Vector3f> edges;
  FrameCloud cloud(const Vector3d& position) const {
    FrameCloud c;
    c.obstacle_points = obstacles.data();
    c.obstacle_count = obstacles.size();
    c.edge_points = edges.data();
    c.edge_count = edges.size();
    c.fov = forward_view(position);
    c.vehicle_position_m = position;
    c.vehicle_forward = Vector3d::UnitX();
    return c;
  }
};

// A wall of points at x = wall_x, y in [y0, y1], z in [0, 2], 0.05 m apart.
Frame wall(double wall_x, double y0, double y1) {
  Frame f;
  for (double y = y0; y <= y1 + 1e-9; y += 0.05)
    for (double z = 0; z <= 2.0 + 1e-9; z += 0.05) f.obstacles.emplace_back(wall_x, y, z);
  return f;
}

// FrameCoverage on a cloud that is not one point per pixel bin: crowded bins, points
// behind the camera and outside the image go to its side list; every answer must still
// be the KD-tree's (and some of both answers must occur, so the test can fail).
TEST(FrameCoverage, AnswersAsTheTreeOnCrowdedAndOutOfViewClouds) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> depth(0.5f, 8.0f), lateral(-6.0f, 6.0f);
    Keyframe frame;
    frame.cloud.reserve(4000);
    for (int i = 0; i < 3000; ++i)
      frame.cloud.push_back(Vector3f(depth(rng), lateral(rng), lateral(rng)));
    for (int i = 0; i < 200; ++i)
      frame.cloud.push_back(Vector3f(-depth(rng), lateral(rng), lateral(rng)));  // behind
    frame.cloud.build();
    frame.fov = forward_view(Vector3d::Zero());
    FrameCoverage coverage;
    coverage.reserve(4000);
    coverage.build(frame);
    EXPECT_GT(coverage.side_list_size(), 200u);  // the points behind, and the crowded bins' extras
    int hits = 0, misses = 0;
    for (int i = 0; i < 4000; ++i) {
      const Vector3f q(depth(rng) * (i % 10 == 0 ? -1.0f : 1.0f), lateral(rng), lateral(rng));
      for (const float radius : {0.05f, 0.1f, 0.3f}) {
        const bool tree = frame.cloud.any_within(q, radius);
        ASSERT_EQ(coverage.any_within(q, radius), tree) << "q " << q.transpose() << " r " << radius;
        (tree ? hits : misses) += 1;
      }
    }
    EXPECT_GT(hits, 500);
    EXPECT_GT(misses, 500);
  }
}

TEST(ObstacleMapBuilder, SameViewMakesNoNewKeyframeAndChangeDoes) {
  ObstacleMapBuilder builder(KeyframePolicy{}, 4096, 256, 4);
  const Frame a = wall(5.0, -1, 1);
  auto m1 = builder.build(a.cloud(Vector3d::Zero()));
  ASSERT_TRUE(m1);
  EXPECT_EQ(builder.keyframe_count(), 1u);                 // the first frame is a keyframe
  auto m2 = builder.build(a.cloud(Vector3d(0.01, 0, 0)));  // the same points again
  EXPECT_EQ(builder.keyframe_count(), 1u);
  EXPECT_EQ(builder.stats().keyframes_created, 1);

  // A wall shifted sideways: the last keyframe's points beyond y=0.5 are > 0.1 m away.
  const Frame b = wall(5.0, -0.5, 1.5);
  auto m3 = builder.build(b.cloud(Vector3d(0.02, 0, 0)));
  EXPECT_EQ(builder.keyframe_count(), 2u);
  EXPECT_EQ(builder.stats().keyframes_pruned, 1);
  // Pruned: only the old points not covered by the new frame (y < -0.5) remain.
  const Keyframe& old = m3->keyframe(0);
  EXPECT_GT(old.cloud.size(), 0u);
  for (const auto& p : old.cloud.points()) EXPECT_LT(p.y(), -0.5 + 0.1);
  // ... while the snapshot published before still sees the unpruned keyframe.
  EXPECT_EQ(m2->keyframe(0).cloud.size(), a.obstacles.size());
  EXPECT_EQ(m1->current_frame().cloud.size(), a.obstacles.size());
}

TEST(ObstacleMapBuilder, QueriesSearchKeyframesOutsideTheViewAndEqualBruteForce) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::printf("QueriesSearchKeyframes: seed %u\n", seed);
    std::mt19937 rng(seed);
    ObstacleMapBuilder builder(KeyframePolicy{}, 4096, 64, 4);
    std::vector<Vector3d> all;  // union of everything kept
    Handle<ObstacleMap> map;
    // Fly along +x; each frame sees a fresh random cluster ahead.
    for (int k = 0; k < 6; ++k) {
      const Vector3d position(k * 1.0, 0, 0);
      Frame f;
      std::uniform_real_distribution<double> ahead(3, 8), side(-1.5, 1.5);
      for (int i = 0; i < 300; ++i)
        f.obstacles.emplace_back(position.x() + ahead(rng), side(rng), side(rng));
      map = builder.build(f.cloud(position));
      ASSERT_TRUE(map);
    }
    ASSERT_GE(map->keyframe_count(), 2u);
    const Keyframe& current = map->current_frame();
    std::vector<Vector3d> union_points, current_points;
    for (const auto& p : current.cloud.points()) current_points.push_back(p.cast<double>());
    union_points = current_points;
    for (std::size_t i = 0; i < map->keyframe_count(); ++i)
      if (&map->keyframe(i) != &current)
        for (const auto& p : map->keyframe(i).cloud.points())
          union_points.push_back(p.cast<double>());
    EXPECT_EQ(map->obstacle_point_count(), union_points.size());

    std::uniform_real_distribution<double> u(-3, 14);
    int outside = 0, inside_current_only = 0;
    for (int i = 0; i < 400; ++i) {
      const Vector3d q(u(rng), u(rng) * 0.5, u(rng) * 0.3);
      double d[3];
      ASSERT_EQ(map->nearest_obstacles(q, 3, nullptr, d), 3);
      const auto all_d = brute_force_distances(union_points, q);
      const auto cur_d = brute_force_distances(current_points, q);
      const double margin = current.fov.inside_margin(q);
      if (margin < 0 || cur_d[2] > margin) {
        ++outside;  // keyframes searched: the answer is the union's
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(d[j], all_d[static_cast<std::size_t>(j)], 1e-5);
      } else {
        ++inside_current_only;  // the current frame is authoritative inside the view
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(d[j], cur_d[static_cast<std::size_t>(j)], 1e-5);
      }
    }
    EXPECT_GT(outside, 0);
    EXPECT_GT(inside_current_only, 0);
  }
}

// Walls sliding sideways 1.2 m per frame (0.8 m overlap: each keyframe loses under half its
// points when pruned) and 0.3 m per frame (most of them pruned): either way the pruned
// version keeps searching the old tree with those points skipped. Queries still equal
// brute force over the surviving points, and no removed point is ever returned.
TEST(ObstacleMapBuilder, PrunedKeyframesSharingATreeAnswerAsBruteForce) {
  for (const double shift : {1.2, 0.3}) {
    SCOPED_TRACE("shift " + std::to_string(shift));
    ObstacleMapBuilder builder(KeyframePolicy{}, 4096, 64, 4);
    Handle<ObstacleMap> map;
    for (int k = 0; k < 5; ++k) {
      // Every other wall stands 0.05 m nearer: still within th_dist, so it covers (and
      // prunes) the overlap, while the removed points differ from the ones replacing them.
      const double x = 5.0 - 0.05 * (k % 2);
      const Frame f = wall(x, -1 + shift * k, 1 + shift * k);
      map = builder.build(f.cloud(Vector3d(0.01 * k, 0, 0)));
      ASSERT_TRUE(map);
    }
    const auto& s = builder.stats();
    EXPECT_EQ(s.keyframes_pruned, 4);
    EXPECT_GT(s.keyframe_points_pruned, 0);
    EXPECT_EQ(s.keyframes_pruned_shared, 4);  // every prune shares, however many points went
    const Keyframe& current = map->current_frame();
    std::vector<Vector3d> union_points, current_points;
    for (const auto& p : current.cloud.points()) current_points.push_back(p.cast<double>());
    union_points = current_points;
    for (std::size_t i = 0; i < map->keyframe_count(); ++i)
      if (&map->keyframe(i) != &current)
        for (const auto& p : map->keyframe(i).cloud.points())
          union_points.push_back(p.cast<double>());
    EXPECT_EQ(map->obstacle_point_count(), union_points.size());
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> ux(-2, 8), uy(-3, 8), uz(-1, 3);
    int searched_keyframes = 0;
    for (int i = 0; i < 600; ++i) {
      const Vector3d q(ux(rng), uy(rng), uz(rng));
      Vector3d points[3];
      double d[3];
      ASSERT_EQ(map->nearest_obstacles(q, 3, points, d), 3);
      const double margin = current.fov.inside_margin(q);
      const auto cur_d = brute_force_distances(current_points, q);
      if (!(margin < 0 || cur_d[2] > margin)) continue;
      ++searched_keyframes;
      const auto all_d = brute_force_distances(union_points, q);
      for (int j = 0; j < 3; ++j) {
        EXPECT_NEAR(d[j], all_d[static_cast<std::size_t>(j)], 1e-5);
        // The point returned is one the map still holds (not a removed one).
        const bool held =
            std::any_of(union_points.begin(), union_points.end(),
                        [&](const Vector3d& p) { return (p - points[j]).norm() < 1e-6; });
        EXPECT_TRUE(held) << points[j].transpose();
      }
    }
    EXPECT_GT(searched_keyframes, 100);
  }
}

TEST(ObstacleMapBuilder, DropsKeyframesWhollyBehindAndCapsTheirNumber) {
  KeyframePolicy policy;
  policy.max_keyframes = 3;
  ObstacleMapBuilder builder(policy, 4096, 64, 4);
  // Every frame is a different wall 5 m ahead: each one is a new keyframe.
  for (int k = 0; k < 6; ++k) builder.build(wall(5.0 + k, -1, 1).cloud(Vector3d(k * 0.01, 0, 0)));
  EXPECT_EQ(builder.keyframe_count(), 3u);
  EXPECT_EQ(builder.stats().keyframes_dropped_oldest, 3);
  // Fly past all of them (x = 20): every old wall is behind; only the new frame remains.
  auto map = builder.build(wall(25.0, -1, 1).cloud(Vector3d(20, 0, 0)));
  EXPECT_EQ(builder.stats().keyframes_dropped_behind, 3);
  EXPECT_EQ(map->keyframe_count(), 1u);
  EXPECT_EQ(&map->keyframe(0), &map->current_frame());
}

// The leaf size shapes the trees, never the answers: builders with leaves of 1, 5, 48 and
// 4096 points (one leaf for everything), fed the same frames (walls seen from moving
// positions, so keyframes are made and pruned), give bit-identical nearest points,
// distances and edges. A leaf size of 0 is refused.
TEST(ObstacleMapBuilder, LeafSizeChangesNoAnswer) {
  const std::vector<std::size_t> leaf_sizes = {48, 1, 5, 4096};
  std::vector<std::unique_ptr<ObstacleMapBuilder>> builders;
  for (const std::size_t leaf : leaf_sizes)
    builders.push_back(std::make_unique<ObstacleMapBuilder>(KeyframePolicy{}, 4096, 4096, 4, leaf));
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  int keyframes_seen = 0;
  for (int frame = 0; frame < 12; ++frame) {
    Frame f = wall(4.0 + 0.3 * frame, -2.0 + 0.2 * frame, 0.5 + 0.2 * frame);
    f.edges = f.obstacles;
    const Vector3d position(0.25 * frame, 0.1 * frame, 0.5);
    std::vector<Handle<ObstacleMap>> maps;
    for (auto& builder : builders) maps.push_back(builder->build(f.cloud(position)));
    keyframes_seen = std::max(keyframes_seen, static_cast<int>(maps[0]->keyframe_count()));
    for (std::size_t b = 0; b < maps.size(); ++b) {  // the trees really differ in shape
      ASSERT_EQ(maps[b]->current_frame().cloud.leaf_size(), leaf_sizes[b]);
      ASSERT_EQ(maps[b]->edges().leaf_size(), leaf_sizes[b]);
    }
    ASSERT_GT(maps[1]->current_frame().cloud.index_memory_bytes(),
              4 * maps[3]->current_frame().cloud.index_memory_bytes());
    for (int i = 0; i < 200; ++i) {
      const Vector3d q = position + Vector3d(u(rng) + 3.0, u(rng), u(rng) * 0.5 + 1.0);
      Vector3d expected_points[3], points[3];
      double expected_distances[3], distances[3];
      const int n = maps[0]->nearest_obstacles(q, 3, expected_points, expected_distances);
      ASSERT_EQ(n, 3);
      Vector3d expected_edge, edge;
      ASSERT_TRUE(maps[0]->nearest_edge(q, &expected_edge));
      for (std::size_t b = 1; b < maps.size(); ++b) {
        SCOPED_TRACE("leaf size " + std::to_string(leaf_sizes[b]) + ", frame " +
                     std::to_string(frame));
        ASSERT_EQ(maps[b]->nearest_obstacles(q, 3, points, distances), n);
        for (int k = 0; k < n; ++k) {
          ASSERT_EQ(points[k], expected_points[k]);
          ASSERT_EQ(distances[k], expected_distances[k]);
        }
        ASSERT_EQ(maps[b]->nearest_distance_within(q, 1.0),
                  maps[0]->nearest_distance_within(q, 1.0));
        ASSERT_TRUE(maps[b]->nearest_edge(q, &edge));
        ASSERT_EQ(edge, expected_edge);
      }
    }
  }
  EXPECT_GE(keyframes_seen, 3);  // the keyframe searches took part
  PointCloudTree tree;
  EXPECT_THROW(tree.set_leaf_size(0), std::invalid_argument);
  EXPECT_THROW(ObstacleMapBuilder(KeyframePolicy{}, 16, 16, 2, 0), std::invalid_argument);
}

TEST(ObstacleMapBuilder, DisabledKeyframesGiveSingleFrameMaps) {
  KeyframePolicy policy;
  policy.enabled = false;
  ObstacleMapBuilder builder(policy, 4096, 64, 4);
  builder.build(wall(5.0, -1, 1).cloud(Vector3d::Zero()));
  auto map = builder.build(wall(9.0, -1, 1).cloud(Vector3d::Zero()));
  EXPECT_EQ(map->keyframe_count(), 0u);
  // Behind the camera (outside the view) only the current wall at x = 9 answers.
  EXPECT_NEAR(map->nearest_distance(Vector3d(-1, 0, 1)), 10.0, 1e-4);
}

TEST(ObstacleMapBuilder, ExhaustedPoolsSkipFramesWithoutCrashing) {
  ObstacleMapBuilder builder(KeyframePolicy{}, 4096, 64, 2);
  std::vector<Handle<ObstacleMap>> held;
  for (int k = 0; k < 4; ++k)
    held.push_back(builder.build(wall(5.0 + k, -1, 1).cloud(Vector3d::Zero())));
  EXPECT_TRUE(held[0]);
  EXPECT_TRUE(held[1]);
  EXPECT_FALSE(held[2]);  // both map slots still held by readers
  EXPECT_EQ(builder.stats().map_pool_exhausted, 2);
  held.clear();
  EXPECT_TRUE(builder.build(wall(5.0, -1, 1).cloud(Vector3d::Zero())));
}

TEST(ObstacleMapBuilder, TooManyPointsAreDroppedAndCounted) {
  ObstacleMapBuilder builder(KeyframePolicy{}, 100, 10, 2);
  auto map = builder.build(wall(5.0, -1, 1).cloud(Vector3d::Zero()));
  EXPECT_EQ(map->current_frame().cloud.size(), 100u);
  EXPECT_GT(builder.stats().points_dropped, 0);
}

// nearest_distance_within(q, limit) is nearest_distance(q) to the bit whenever that is
// below the limit and +inf otherwise, on maps with keyframes, fields of view and pruned
// keyframes sharing a tree (so its own tree-selection rule and culls must match), over
// limits from far below to far above the typical distance, including the distance itself.
TEST(ObstacleMap, DistanceWithinALimitEqualsNearestDistanceBelowIt) {
  const double limits[] = {0.01,
                           0.1,
                           0.25,
                           0.5,
                           0.8,
                           0.85,
                           1.5,
                           3.0,
                           8.0,
                           50.0,
                           std::numeric_limits<double>::infinity()};
  const double inf = std::numeric_limits<double>::infinity();
  int below = 0, above = 0;
  auto check = [&](const ObstacleMap& map, const Vector3d& q) {
    const double exact = map.nearest_distance(q);
    auto one = [&](double limit) {
      const double within = map.nearest_distance_within(q, limit);
      if (exact < limit) {
        ++below;
        EXPECT_EQ(within, exact) << "q " << q.transpose() << " limit " << limit;
      } else {
        ++above;
        EXPECT_EQ(within, inf) << "q " << q.transpose() << " limit " << limit << " exact " << exact;
      }
    };
    for (double limit : limits) one(limit);
    if (std::isfinite(exact)) {  // the boundary: just above, at, just below the distance
      one(std::nextafter(exact, inf));
      one(exact);
      one(std::nextafter(exact, 0.0));
    }
  };
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::printf("DistanceWithinALimit: seed %u\n", seed);
    std::mt19937 rng(seed);
    // A single-frame map (unlimited view, no keyframes).
    ObstacleMap single;
    single.build_from_points(random_cloud(rng, 500, 5.0), random_cloud(rng, 10, 5.0));
    for (const auto& q : random_cloud(rng, 200, 7.0)) check(single, q);
    // Random clusters ahead of a vehicle moving along +x: keyframes outside the view.
    ObstacleMapBuilder builder(KeyframePolicy{}, 4096, 64, 4);
    Handle<ObstacleMap> map;
    for (int k = 0; k < 6; ++k) {
      const Vector3d position(k * 1.0, 0, 0);
      Frame f;
      std::uniform_real_distribution<double> ahead(3, 8), side(-1.5, 1.5);
      for (int i = 0; i < 300; ++i)
        f.obstacles.emplace_back(position.x() + ahead(rng), side(rng), side(rng));
      map = builder.build(f.cloud(position));
      ASSERT_TRUE(map);
    }
    ASSERT_GE(map->keyframe_count(), 2u);
    std::uniform_real_distribution<double> u(-3, 14);
    for (int i = 0; i < 400; ++i) check(*map, Vector3d(u(rng), u(rng) * 0.5, u(rng) * 0.3));
  }
  // Sliding walls: pruned keyframes that keep searching their predecessor's tree.
  ObstacleMapBuilder builder(KeyframePolicy{}, 4096, 64, 4);
  Handle<ObstacleMap> map;
  for (int k = 0; k < 5; ++k) {
    const Frame f = wall(5.0 - 0.05 * (k % 2), -1 + 1.2 * k, 1 + 1.2 * k);
    map = builder.build(f.cloud(Vector3d(0.01 * k, 0, 0)));
    ASSERT_TRUE(map);
  }
  ASSERT_GT(builder.stats().keyframes_pruned_shared, 0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-2, 8), uy(-3, 8), uz(-1, 3);
  for (int i = 0; i < 600; ++i) check(*map, Vector3d(ux(rng), uy(rng), uz(rng)));
  // An empty map: +inf at every limit.
  ObstacleMap empty;
  empty.build_from_points({}, {});
  EXPECT_EQ(empty.nearest_distance_within(Vector3d::Zero(), inf), inf);
  EXPECT_GT(below, 1000);
  EXPECT_GT(above, 1000);
}

}  // namespace
}  // namespace kestrel::models
