// Scene files: parse, save, round trip, every error kind, analytic distances and boxes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "executive/base/error.hpp"
#include "models/scene/scene.hpp"

namespace {

using namespace kestrel::models;
namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path dir =
      fs::temp_directory_path() / ("kestrel_scene_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

const char* kCube = R"(# unit cube, 12 triangles
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v 0.5 0.5 0.5
v -0.5 0.5 0.5
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
)";

const char* kScene = R"(name: test
start: [0, 0, 1.5]
start_yaw_rad: 0.25
goal: [20, 1, 1.5]
bounds: {min: [-5, -10, 0], max: [30, 10, 8]}
ground_plane: false
obstacles:
  - {type: cylinder, center: [5, 0, 2], radius: 0.3, height: 4}
  - {type: cylinder, center: [6, 1, 2], radius: 0.2, height: 3, axis: [1, 0, 1]}
  - {type: box, center: [8, 0, 1], size: [1, 2, 3], yaw_rad: 0.5}
  - {type: box, center: [9, 0, 1], size: [1, 1, 1], quaternion_wxyz: [0.9, 0.1, 0.2, 0.3], name: tilted}
  - {type: sphere, center: [10, -1, 2], radius: 0.7}
  - {type: capsule, a: [12, 0, 1], b: [12, 2, 3], radius: 0.1}
  - {type: mesh, path: meshes/cube.obj, position: [15, 0, 1], yaw_rad: 0.3, scale: 2}
)";

class SceneFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir();
    fs::create_directories(dir_ / "meshes");
    write(dir_ / "meshes" / "cube.obj", kCube);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SceneFileTest, ParsesEveryShapeKind) {
  write(dir_ / "s.yaml", kScene);
  const Scene s = load_scene((dir_ / "s.yaml").string());
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.start, Eigen::Vector3d(0, 0, 1.5));
  EXPECT_EQ(s.goal, Eigen::Vector3d(20, 1, 1.5));
  EXPECT_DOUBLE_EQ(s.start_yaw_rad, 0.25);
  EXPECT_FALSE(s.ground_plane);
  EXPECT_EQ(s.bounds.min(), Eigen::Vector3d(-5, -10, 0));
  ASSERT_EQ(s.obstacles.size(), 7u);
  EXPECT_STREQ(shape_kind(s.obstacles[0].shape), "cylinder");
  EXPECT_EQ(s.obstacles[0].source_line, 8);
  const auto& tilted = std::get<Cylinder>(s.obstacles[1].shape);
  EXPECT_NEAR(tilted.axis.norm(), 1.0, 1e-15);  // normalised on load
  EXPECT_NEAR(tilted.axis.x(), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(s.obstacles[3].name, "tilted");
  EXPECT_NEAR(std::get<Box>(s.obstacles[3].shape).orientation.norm(), 1.0, 1e-15);
  const auto& mesh = std::get<TriangleMesh>(s.obstacles[6].shape);
  EXPECT_EQ(mesh.triangles.size(), 12u);
  // Placed: the cube of edge 2 centred at (15, 0, 1).
  const auto box = bounding_box(mesh);
  EXPECT_NEAR(box.center().x(), 15, 1e-9);
  EXPECT_NEAR(box.min().z(), 0, 1e-9);
  EXPECT_NEAR(box.max().z(), 2, 1e-9);
}

TEST_F(SceneFileTest, SaveRoundTripsExactly) {
  write(dir_ / "s.yaml", kScene);
  const Scene a = load_scene((dir_ / "s.yaml").string());
  // Saved into another folder: the mesh path must be rewritten relative to it.
  fs::create_directories(dir_ / "out" / "deeper");
  const std::string out = (dir_ / "out" / "deeper" / "copy.yaml").string();
  save_scene(a, out);
  const Scene b = load_scene(out);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.goal, b.goal);
  EXPECT_EQ(a.start_yaw_rad, b.start_yaw_rad);
  EXPECT_EQ(a.bounds.min(), b.bounds.min());
  EXPECT_EQ(a.bounds.max(), b.bounds.max());
  EXPECT_EQ(a.ground_plane, b.ground_plane);
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    EXPECT_STREQ(shape_kind(a.obstacles[i].shape), shape_kind(b.obstacles[i].shape));
    EXPECT_EQ(a.obstacles[i].name, b.obstacles[i].name);
    // Same geometry: the same distance from probe points, bit for bit.
    std::mt19937 gen(1);
    std::uniform_real_distribution<double> u(-5, 25);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d p(u(gen), u(gen) * 0.3, u(gen) * 0.2);
      EXPECT_EQ(distance_to_shape(a.obstacles[i].shape, p),
                distance_to_shape(b.obstacles[i].shape, p))
          << i;
    }
  }
  // Saving the reloaded scene again gives the same bytes.
  EXPECT_EQ(scene_to_text(a, out), scene_to_text(b, out));
  EXPECT_NE(scene_to_text(b, out).find("../../meshes/cube.obj"), std::string::npos);
}

TEST_F(SceneFileTest, MinimalFileTakesDefaults) {
  write(dir_ / "m.yaml", "start: [0, 0, 1]\ngoal: [5, 0, 1]\n");
  const Scene s = load_scene((dir_ / "m.yaml").string());
  EXPECT_TRUE(s.obstacles.empty());
  EXPECT_TRUE(s.ground_plane);
  EXPECT_EQ(s.start_yaw_rad, 0.0);
  EXPECT_NE(scene_to_text(s, "x.yaml").find("start_yaw_rad: 0"), std::string::npos);
}

// Every error names file, line, obstacle index, key and value.
struct ErrorCase {
  std::string text;
  std::string expected;
};

class SceneErrorTest : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(SceneErrorTest, MessageNamesWhatAndWhere) {
  const ErrorCase& c = GetParam();
  try {
    parse_scene(c.text, "bad.yaml");
    FAIL() << "no error for:\n" << c.text;
  } catch (const kestrel::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos)
        << "message: " << e.what() << "\nexpected to contain: " << c.expected;
  }
}

const std::string kHead = "start: [0, 0, 1]\ngoal: [5, 0, 1]\nobstacles:\n";

INSTANTIATE_TEST_SUITE_P(
    AllKinds, SceneErrorTest,
    ::testing::Values(
        ErrorCase{"start: [0, 0\n", "bad.yaml:"},  // bad YAML
        ErrorCase{"- 1\n", "bad.yaml:1: a scene file must be a YAML map"},
        ErrorCase{"goal: [5, 0, 1]\n", "bad.yaml:1: 'start' is missing"},
        ErrorCase{"start: [0, 0]\ngoal: [1, 0, 1]\n",
                  "bad.yaml:1: 'start' must be a list of 3 numbers (got [0, 0])"},
        ErrorCase{"start: [0, 0, x]\ngoal: [1, 0, 1]\n",
                  "'start' must be a list of 3 numbers (got [0, 0, x])"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [1, 0, 1]\nstart_yaw_rad: north\n",
                  "bad.yaml:3: 'start_yaw_rad' must be a number (got north)"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [1, 0, 1]\nstrat: 1\n",
                  "bad.yaml:3: unknown key 'strat'"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [1, 0, 1]\nground_plane: maybe\n",
                  "bad.yaml:3: 'ground_plane' must be true or false (got maybe)"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [1, 0, 1]\nbounds: {min: [0, 0, 0], max: [1, -1, 1]}\n",
                  "bad.yaml:3: 'bounds' needs min < max on every axis (got {min: [0, 0, 0], max: "
                  "[1, -1, 1]})"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [1, 0, 1]\nobstacles: 3\n",
                  "bad.yaml:3: 'obstacles' must be a list (got 3)"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [10, 10, 1]\ngoal_arc: {center_m: [0, 10], turn: up}\n",
                  "bad.yaml:3: 'turn' must be left or right (got up)"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [10, 10, 1]\ngoal_arc: {center_m: [0, 10, 0]}\n",
                  "bad.yaml:3: 'center_m' must be a list of 2 numbers (got [0, 10, 0])"},
        ErrorCase{"start: [0, 0, 1]\ngoal: [12, 10, 1]\ngoal_arc: {center_m: [0, 10]}\n",
                  "'center_m' must be as far from the goal as from the start (start 10 m, goal 12 "
                  "m: not one circle)"},
        ErrorCase{kHead + "  - {type: cylinder, center: [1, 0, 1], radius: 0.3, height: 2}\n"
                          "  - {type: cylinder, center: [2, 0, 1], radius: -1, height: 2}\n",
                  "bad.yaml:5: obstacle 1 (cylinder): 'radius' must be > 0 (got -1)"},
        ErrorCase{kHead + "  - {type: cylinder, center: [1, 0, 1], height: 2}\n",
                  "bad.yaml:4: obstacle 0 (cylinder): 'radius' is missing"},
        ErrorCase{
            kHead +
                "  - {type: cylinder, center: [1, 0, 1], radius: 1, height: 2, axis: [0, 0, 0]}\n",
            "obstacle 0 (cylinder): 'axis' must not be the zero vector (got [0, 0, 0])"},
        ErrorCase{kHead + "  - {type: cylinder, centre: [1, 0, 1], radius: 1, height: 2}\n",
                  "bad.yaml:4: obstacle 0 (cylinder): unknown key 'centre'"},
        ErrorCase{kHead + "  - {type: cone, center: [1, 0, 1]}\n",
                  "bad.yaml:4: obstacle 0: 'type' must be one of cylinder, box, sphere, capsule, "
                  "mesh (got cone)"},
        ErrorCase{kHead + "  - {center: [1, 0, 1]}\n", "bad.yaml:4: obstacle 0: 'type' is missing"},
        ErrorCase{kHead + "  - 7\n", "bad.yaml:4: obstacle 0: must be a map with a 'type' (got 7)"},
        ErrorCase{kHead + "  - {type: box, center: [1, 0, 1], size: [1, 0, 1]}\n",
                  "obstacle 0 (box): 'size' must hold numbers > 0 (got [1, 0, 1])"},
        ErrorCase{kHead + "  - {type: box, center: [1, 0, 1], size: [1, 1, 1], yaw_rad: 1, "
                          "quaternion_wxyz: [1, 0, 0, 0]}\n",
                  "obstacle 0 (box): 'quaternion_wxyz' conflicts with 'yaw_rad'"},
        ErrorCase{kHead + "  - {type: box, center: [1, 0, 1], size: [1, 1, 1], quaternion_wxyz: "
                          "[0, 0, 0, 0]}\n",
                  "obstacle 0 (box): 'quaternion_wxyz' must not be zero (got [0, 0, 0, 0])"},
        ErrorCase{kHead + "  - {type: sphere, center: [1, 0, 1], radius: .nan}\n",
                  "obstacle 0 (sphere): 'radius' must be finite (got .nan)"},
        ErrorCase{kHead + "  - {type: capsule, a: [1, 0, 1], b: [1, 0], radius: 0.1}\n",
                  "obstacle 0 (capsule): 'b' must be a list of 3 numbers (got [1, 0])"},
        ErrorCase{kHead + "  - {type: mesh, path: nowhere.obj}\n",
                  "bad.yaml:4: obstacle 0 (mesh): 'path' cannot be read: nowhere.obj: no such file "
                  "(got nowhere.obj)"},
        ErrorCase{kHead + "  - {type: mesh, path: a.obj, scale: -2}\n",
                  "obstacle 0 (mesh): 'scale' must be > 0 (got -2)"}));

TEST(SceneFile, MissingFileIsNamed) {
  EXPECT_THROW(
      {
        try {
          load_scene("/nonexistent/scene.yaml");
        } catch (const kestrel::ConfigError& e) {
          EXPECT_STREQ(e.what(), "/nonexistent/scene.yaml: cannot open scene file");
          throw;
        }
      },
      kestrel::ConfigError);
}

// --- analytic distances, checked against brute force and by hand ----------------------
TEST(SceneDistance, CylinderSignedDistance) {
  Cylinder c;
  c.center = {1, 2, 3};
  c.radius_m = 0.5;
  c.height_m = 2;
  EXPECT_NEAR(distance_to_shape(c, {3, 2, 3}), 1.5, 1e-12);        // beside
  EXPECT_NEAR(distance_to_shape(c, {1, 2, 6}), 2.0, 1e-12);        // above
  EXPECT_NEAR(distance_to_shape(c, {1 + 3.5, 2, 8}), 5.0, 1e-12);  // off the rim: (3, 4)
  EXPECT_NEAR(distance_to_shape(c, {1, 2, 3}), -0.5, 1e-12);       // inside, nearest the side
  EXPECT_NEAR(distance_to_shape(c, {1, 2, 3.9}), -0.1, 1e-12);     // inside, nearest the cap
  Cylinder tilted = c;
  tilted.axis = Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(distance_to_shape(tilted, {1, 2, 5}), 1.5, 1e-12);
  EXPECT_NEAR(distance_to_shape(tilted, {3, 2, 3}), 1.0, 1e-12);
}

TEST(SceneDistance, BoxSignedDistance) {
  Box b;
  b.center = {0, 0, 0};
  b.size_m = {2, 4, 6};
  b.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());  // x extent 4, y extent 2
  EXPECT_NEAR(distance_to_shape(b, {3, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(distance_to_shape(b, {0, 2, 0}), 1.0, 1e-12);
  EXPECT_NEAR(distance_to_shape(b, {5, 4, 0}), std::hypot(3, 3), 1e-12);
  EXPECT_NEAR(distance_to_shape(b, {0, 0, 0}), -1.0, 1e-12);
}

TEST(SceneDistance, SphereCapsuleAndMeshAgreeWithBruteForce) {
  Capsule cap;
  cap.a = {0, 0, 0};
  cap.b = {0, 0, 2};
  cap.radius_m = 0.25;
  EXPECT_NEAR(distance_to_shape(cap, {1, 0, 1}), 0.75, 1e-12);
  EXPECT_NEAR(distance_to_shape(cap, {0, 0, 3}), 0.75, 1e-12);
  EXPECT_NEAR(distance_to_shape(cap, {0, 0, 1}), -0.25, 1e-12);
  Sphere s;
  s.center = {1, 1, 1};
  s.radius_m = 1;
  EXPECT_NEAR(distance_to_shape(s, {1, 1, 4}), 2.0, 1e-12);
  // A mesh of one triangle: brute force over a fine sampling of the triangle.
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0.5}};
  m.triangles = {{0, 1, 2}};
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-2, 3);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d p(u(gen), u(gen), u(gen));
    double best = 1e9;
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; i + j <= 400; ++j) {
        const Eigen::Vector3d q = m.vertices[0] + (m.vertices[1] - m.vertices[0]) * (i / 400.0) +
                                  (m.vertices[2] - m.vertices[0]) * (j / 400.0);
        best = std::min(best, (p - q).norm());
      }
    const double d = distance_to_shape(m, p);
    EXPECT_LE(d, best + 1e-12);
    EXPECT_NEAR(d, best, 0.01);
  }
}

TEST(SceneBounds, BoxesContainSurfaceSamples) {
  Cylinder c;
  c.center = {1, 2, 3};
  c.radius_m = 0.4;
  c.height_m = 3;
  c.axis = Eigen::Vector3d(1, 1, 0.5).normalized();
  Box b;
  b.center = {0, 1, 0};
  b.size_m = {1, 2, 3};
  b.orientation = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized();
  const auto cb = bounding_box(c);
  const auto bb = bounding_box(b);
  // Tight: surface points touch every face of the box (within sampling), none outside.
  Eigen::AlignedBox3d seen_c, seen_b;
  const Eigen::Vector3d u = c.axis.unitOrthogonal(), v = c.axis.cross(u);
  for (int i = 0; i < 3600; ++i) {
    const double th = 2 * M_PI * i / 3600;
    for (double h : {-1.5, 1.5})
      seen_c.extend(c.center + h * c.axis + c.radius_m * (std::cos(th) * u + std::sin(th) * v));
  }
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1 ? 0.5 : -0.5) * 1, (i & 2 ? 0.5 : -0.5) * 2,
                                 (i & 4 ? 0.5 : -0.5) * 3);
    seen_b.extend(b.center + b.orientation * corner);
  }
  EXPECT_TRUE(cb.contains(seen_c));
  EXPECT_NEAR((cb.min() - seen_c.min()).norm(), 0, 1e-5);
  EXPECT_NEAR((cb.max() - seen_c.max()).norm(), 0, 1e-5);
  EXPECT_NEAR((bb.min() - seen_b.min()).norm(), 0, 1e-12);
  EXPECT_NEAR((bb.max() - seen_b.max()).norm(), 0, 1e-12);
}

// A scene for verification only: start and goal may be left out; a flight needs both.
TEST(SceneUse, VerificationScenesNeedNoStartOrGoal) {
  const std::string text =
      "name: room\nground_z_m: 0.5\nobstacles:\n  - {type: sphere, center: [1, 2, 3], radius: "
      "0.5}\n";
  const Scene s = parse_scene(text, "room.yaml", SceneUse::kVerify);
  EXPECT_FALSE(s.has_start);
  EXPECT_FALSE(s.has_goal);
  EXPECT_EQ(s.obstacles.size(), 1u);
  EXPECT_DOUBLE_EQ(s.ground_z_m, 0.5);
  // Saved without them, it reads back the same way (and still is no flight scene).
  const std::string saved = scene_to_text(s, "room.yaml");
  EXPECT_EQ(saved.find("start:"), std::string::npos);
  EXPECT_EQ(saved.find("goal:"), std::string::npos);
  EXPECT_EQ(scene_to_text(parse_scene(saved, "room.yaml", SceneUse::kVerify), "room.yaml"), saved);

  try {
    parse_scene(text, "room.yaml");  // a flight scene (the default)
    FAIL() << "a flight scene without start was accepted";
  } catch (const kestrel::ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "room.yaml:1: 'start' is missing: a scene to fly (kestrel run, kestrel eval) "
                 "needs 'start' and 'goal'; only a scene for kestrel verify may leave them out");
  }
  try {
    parse_scene("start: [0, 0, 1]\n", "s.yaml");
    FAIL() << "a flight scene without goal was accepted";
  } catch (const kestrel::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'goal' is missing"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_scene("goal_arc: {center_m: [0, 30]}\n", "arc.yaml", SceneUse::kVerify),
               kestrel::ConfigError);
  const Scene full =
      parse_scene("start: [0, 0, 1]\ngoal: [9, 0, 1]\n", "f.yaml", SceneUse::kVerify);
  EXPECT_TRUE(full.has_start && full.has_goal);
  EXPECT_DOUBLE_EQ(full.goal.x(), 9.0);
}

}  // namespace
