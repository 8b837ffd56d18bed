// Procedural scenes: reproducible to the byte, clear zones kept, Poisson density.
#include <gtest/gtest.h>

#include <cmath>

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
                         ::testing::Values("forest", "blocks", "rings", "pillars", "corridor"));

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
