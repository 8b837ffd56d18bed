// Procedural scenes: reproducible to the byte, clear zones kept, Poisson density.
#include <gtest/gtest.h>

#include <cmath>
#include <queue>

#include "executive/base/error.hpp"
#include "models/scene/procedural.hpp"

namespace {

using namespace kestrel::models;

ProceduralOptions options(const std::string& kind, std::uint64_t seed) {
  ProceduralOptions o;
  o.kind = kind;
  o.seed = seed;
  return o;
}

class EveryKind : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryKind, SameSeedSameBytesOtherSeedOtherScene) {
  const std::string a = scene_to_text(generate_scene(options(GetParam(), 7)), "a.yaml");
  const std::string b = scene_to_text(generate_scene(options(GetParam(), 7)), "a.yaml");
  const std::string c = scene_to_text(generate_scene(options(GetParam(), 8)), "a.yaml");
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // And the file reads back to the same text.
  EXPECT_EQ(scene_to_text(parse_scene(a, "a.yaml"), "a.yaml"), a);
}

TEST_P(EveryKind, StartAndGoalKeepTheirClearZone) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    ProceduralOptions o = options(GetParam(), seed);
    o.clear_radius_m = 2.5;
    const Scene s = generate_scene(o);
    ASSERT_FALSE(s.obstacles.empty()) << GetParam() << " seed " << seed;
    for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
      EXPECT_GE(distance_to_shape(s.obstacles[i].shape, s.start), 2.5 - 1e-3)
          << "seed " << seed << " obstacle " << i;
      EXPECT_GE(distance_to_shape(s.obstacles[i].shape, s.goal), 2.5 - 1e-3)
          << "seed " << seed << " obstacle " << i;
    }
    EXPECT_TRUE(s.bounds.contains(s.start));
    EXPECT_TRUE(s.bounds.contains(s.goal));
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, EveryKind,
                         ::testing::Values("forest", "blocks", "rings", "pillars", "corridor",
                                           "wall", "canopy", "dead_end", "overhang"));

TEST(Forest, DefaultCourseIsTheEvaluationCourse) {
  const Scene s = generate_scene(options("forest", 1));
  EXPECT_EQ(s.start, Eigen::Vector3d(0, 0, 1.5));
  EXPECT_EQ(s.goal, Eigen::Vector3d(50, 0, 1.5));
  EXPECT_GE((s.goal - s.start).norm(), 40.0);
  for (const auto& o : s.obstacles) {
    const auto& c = std::get<Cylinder>(o.shape);
    EXPECT_EQ(c.axis, Eigen::Vector3d::UnitZ());
    EXPECT_GE(c.radius_m, 0.15);
    EXPECT_LE(c.radius_m, 0.35);
    EXPECT_NEAR(c.center.z() - 0.5 * c.height_m, 0.0, 1e-12);  // stands on the ground
  }
}

TEST(Forest, TreeCountFollowsThePoissonDensity) {
  // Over 40 seeds the total count is Poisson(40 * density * area) minus the few trees the
  // clear zones remove (two discs of radius 2 + r: about 2 * pi * 2.35^2 m^2 per course).
  ProceduralOptions o = options("forest", 0);
  const double area = placement_area_m2(o);
  const double density = 1.0 / 25;
  const double clear_area = 2 * M_PI * std::pow(2.0 + 0.25, 2);
  const double expected_per_scene = density * (area - clear_area);
  double total = 0;
  const int n = 40;
  for (int seed = 0; seed < n; ++seed) {
    o.seed = seed;
    total += static_cast<double>(generate_scene(o).obstacles.size());
  }
  const double expected = n * expected_per_scene;
  // 4 sigma of a Poisson count.
  EXPECT_NEAR(total, expected, 4 * std::sqrt(expected)) << "expected " << expected;
  EXPECT_NEAR(expected_per_scene, 46.6, 0.5);  // 60 m x 20 m at 1/25, for the record
}

TEST(Forest, DensityOptionScalesTheCount) {
  ProceduralOptions o = options("forest", 3);
  o.density_per_m2 = 0.2;
  o.clear_radius_m = 0;
  const double expected = 0.2 * placement_area_m2(o);
  const double got = static_cast<double>(generate_scene(o).obstacles.size());
  EXPECT_NEAR(got, expected, 4 * std::sqrt(expected));
}

TEST(Forest, BranchesAreCapsulesOnTheirTrunk) {
  ProceduralOptions o = options("forest", 5);
  o.branches = true;
  const Scene with = generate_scene(o);
  o.branches = false;
  const Scene without = generate_scene(o);
  int capsules = 0, trunks = 0;
  for (const auto& ob : with.obstacles) {
    if (const auto* c = std::get_if<Capsule>(&ob.shape)) {
      ++capsules;
      // Its root point lies on a trunk axis of the same tree (name "tree_k/branch_j").
      const std::string tree = ob.name.substr(0, ob.name.find('/'));
      bool found = false;
      for (const auto& t : with.obstacles)
        if (t.name == tree)
          found = std::abs(distance_to_shape(t.shape, c->a) +
                           std::get<Cylinder>(t.shape).radius_m) < 1e-3;
      EXPECT_TRUE(found) << ob.name;
    } else {
      ++trunks;
    }
  }
  EXPECT_GT(capsules, trunks);                                            // Poisson(3) per tree
  EXPECT_EQ(static_cast<std::size_t>(trunks), without.obstacles.size());  // same trees either way
}

TEST(Procedural, BadOptionsAreRejectedWithTheValue) {
  ProceduralOptions o = options("forest", 1);
  o.radius_min_m = 0.5;
  o.radius_max_m = 0.2;
  try {
    generate_scene(o);
    FAIL();
  } catch (const kestrel::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--radius-max must be >= --radius-min (got 0.2 < 0.5)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(generate_scene(options("volcano", 1)), kestrel::ConfigError);
  o = options("forest", 1);
  o.length_m = 0;
  EXPECT_THROW(generate_scene(o), kestrel::ConfigError);
}

TEST(Corridor, GoalLiesOnTheArc) {
  const Scene s = generate_scene(options("corridor", 2));
  // Centre-line radius 30 m about (0, 30): start and goal both on it, 60 m of arc apart.
  const Eigen::Vector2d centre(0, 30);
  EXPECT_NEAR((s.start.head<2>() - centre).norm(), 30, 1e-3);
  EXPECT_NEAR((s.goal.head<2>() - centre).norm(), 30, 1e-3);
  const double angle = std::acos(
      (s.start.head<2>() - centre).normalized().dot((s.goal.head<2>() - centre).normalized()));
  EXPECT_NEAR(angle * 30, 60, 1e-2);
  // The scene states its arc for the goal task, and the file keeps it.
  ASSERT_TRUE(s.goal_arc.has_value());
  EXPECT_EQ(s.goal_arc->center_m, centre);
  EXPECT_TRUE(s.goal_arc->counterclockwise);
  const Scene back = parse_scene(scene_to_text(s, "c.yaml"), "c.yaml");
  ASSERT_TRUE(back.goal_arc.has_value());
  EXPECT_EQ(back.goal_arc->center_m, centre);
  EXPECT_TRUE(back.goal_arc->counterclockwise);
  // Other kinds have no arc.
  EXPECT_FALSE(generate_scene(options("forest", 2)).goal_arc.has_value());
}

}  // namespace

// ---- hard worlds ------------------------------------------------------------------------
namespace {

// Is there a way from start to goal for a sphere of radius `clear_m`? Breadth-first search
// over a 0.5 m grid aligned with the start (cells free when their centre is at least
// clear_m from every obstacle and the ground, below z_max_m); neighbouring free centres
// 0.5 m apart keep the segment between them at least clear_m - 0.25 m from everything.
bool passable(const Scene& s, double clear_m, double z_max_m) {
  constexpr double h = 0.5;
  const Eigen::Vector3d lo = s.bounds.min();
  const int nx = static_cast<int>((s.bounds.max().x() - lo.x()) / h) + 1;
  const int ny = static_cast<int>((s.bounds.max().y() - lo.y()) / h) + 1;
  const int nz = static_cast<int>((std::min(z_max_m, s.bounds.max().z()) - lo.z()) / h) + 1;
  auto centre = [&](int i, int j, int k) -> Eigen::Vector3d {
    return Eigen::Vector3d(lo.x() + h * i, lo.y() + h * j, lo.z() + h * k);
  };
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const auto& o : s.obstacles) boxes.push_back(bounding_box(o.shape));
  auto free = [&](const Eigen::Vector3d& p) {
    if (p.z() - s.ground_z_m < clear_m || p.z() > s.bounds.max().z() - clear_m) return false;
    for (std::size_t b = 0; b < boxes.size(); ++b)
      if (boxes[b].exteriorDistance(p) < clear_m &&
          distance_to_shape(s.obstacles[b].shape, p) < clear_m)
        return false;
    return true;
  };
  auto index = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - lo) / h;
    return Eigen::Vector3i(static_cast<int>(std::lround(q.x())),
                           static_cast<int>(std::lround(q.y())),
                           static_cast<int>(std::lround(q.z())));
  };
  std::vector<signed char> state(static_cast<std::size_t>(nx) * ny * nz, -1);  // -1 unknown
  auto id = [&](const Eigen::Vector3i& c) {
    return (static_cast<std::size_t>(c.x()) * ny + c.y()) * nz + c.z();
  };
  const Eigen::Vector3i start = index(s.start), goal = index(s.goal);
  std::queue<Eigen::Vector3i> open;
  open.push(start);
  state[id(start)] = 1;
  const int steps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  while (!open.empty()) {
    const Eigen::Vector3i c = open.front();
    open.pop();
    if (c == goal) return true;
    for (const auto& d : steps) {
      const Eigen::Vector3i n = c + Eigen::Vector3i(d[0], d[1], d[2]);
      if (n.x() < 0 || n.y() < 0 || n.z() < 0 || n.x() >= nx || n.y() >= ny || n.z() >= nz)
        continue;
      signed char& st = state[id(n)];
      if (st != -1) continue;
      st = free(centre(n.x(), n.y(), n.z())) ? 1 : 0;
      if (st == 1) open.push(n);
    }
  }
  return false;
}

// True when the straight segment start -> goal passes within clear_m of an obstacle.
bool line_blocked(const Scene& s, double clear_m) {
  for (double u = 0; u <= 1.0; u += 0.002) {
    const Eigen::Vector3d p = s.start + u * (s.goal - s.start);
    for (const auto& o : s.obstacles)
      if (distance_to_shape(o.shape, p) < clear_m) return true;
  }
  return false;
}

constexpr double kVehicleClear_m = 0.1 + 0.25;  // vehicle radius + margin (grid included)

}  // namespace

class HardKind : public ::testing::TestWithParam<std::string> {};

TEST_P(HardKind, BlocksTheLineButHasAWayThroughWithinTheCeiling) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Scene s = generate_scene(options(GetParam(), seed));
    EXPECT_TRUE(passable(s, kVehicleClear_m, 6.0)) << GetParam() << " seed " << seed;
    // Every obstacle inside the scene bounds (the planner's altitude limits come from them).
    for (const auto& o : s.obstacles) {
      const Eigen::AlignedBox3d b = bounding_box(o.shape);
      EXPECT_GE(b.min().z(), s.bounds.min().z() - 1e-9) << o.name;
      EXPECT_LE(b.max().z(), s.bounds.max().z() + 1e-9) << o.name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, HardKind,
                         ::testing::Values("wall", "canopy", "dead_end", "overhang"));

TEST(HardWorlds, WallAndPocketAndBeamsBlockTheStraightLine) {
  for (const char* kind : {"wall", "dead_end", "overhang"})
    for (std::uint64_t seed = 1; seed <= 3; ++seed)
      EXPECT_TRUE(line_blocked(generate_scene(options(kind, seed)), kVehicleClear_m))
          << kind << " seed " << seed;
}

TEST(HardWorlds, WallWindowIsTheOnlyWayAndFitsTheVehicle) {
  ProceduralOptions o = options("wall", 5);
  o.density_per_m2 = 0.0;
  o.window_size_m = 1.6;
  o.window_offset_m = 0.6;
  Scene s = generate_scene(o);
  ASSERT_EQ(s.obstacles.size(), 4u);  // left, right, below, above
  // The window centre is 0.8 m from the frame: the vehicle sphere plus margin fits.
  const double x = 25.0;
  double best = -1;
  for (double y : {-0.6, 0.6}) {
    double d = 1e9;
    for (const auto& ob : s.obstacles)
      d = std::min(d, distance_to_shape(ob.shape, Eigen::Vector3d(x, y, 1.5)));
    best = std::max(best, d);
  }
  EXPECT_NEAR(best, 0.8, 1e-9);
  EXPECT_TRUE(passable(s, kVehicleClear_m, 6.0));
  // A window smaller than the vehicle seals the wall: the search can fail.
  o.window_size_m = 0.5;
  EXPECT_FALSE(passable(generate_scene(o), kVehicleClear_m, 6.0));
  // Several walls, gaps instead of windows.
  o.window_size_m = 1.6;
  o.walls = 3;
  o.gap = true;
  s = generate_scene(o);
  EXPECT_EQ(s.obstacles.size(), 6u);
  EXPECT_TRUE(passable(s, kVehicleClear_m, 6.0));
}

TEST(HardWorlds, BadWallOptionsAreRefused) {
  ProceduralOptions o = options("wall", 1);
  o.walls = 0;
  EXPECT_THROW(generate_scene(o), kestrel::ConfigError);
  o.walls = 1;
  o.window_height_m = 0.5;  // window would reach under the ground
  EXPECT_THROW(generate_scene(o), kestrel::ConfigError);
  o = options("canopy", 1);
  o.branches_per_tree = -1;
  EXPECT_THROW(generate_scene(o), kestrel::ConfigError);
}

TEST(HardWorlds, CanopyHasBranchesAsCylinders) {
  const Scene s = generate_scene(options("canopy", 2));
  int trunks = 0, branches = 0;
  for (const auto& o : s.obstacles) {
    const auto& c = std::get<Cylinder>(o.shape);
    if (o.name.find("/branch_") != std::string::npos) {
      ++branches;
      EXPECT_LT(std::abs(c.axis.z()), std::sin(M_PI / 9) + 1e-3) << o.name;
      EXPECT_GE(c.height_m, 1.0 - 1e-9);
      EXPECT_LE(c.height_m, 2.5 + 1e-9);
    } else {
      ++trunks;
    }
  }
  EXPECT_GT(trunks, 20);
  EXPECT_GT(branches, 3 * trunks);  // Poisson(6) per tree, a few dropped near start/goal
}
