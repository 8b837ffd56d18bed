// Importers on the real published assets (skipped when ../shared/data is absent).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "executive/base/error.hpp"
#include "models/scene/import.hpp"

namespace {

using namespace kestrel::models;
namespace fs = std::filesystem;

const fs::path kForestDir = fs::path(KESTREL_DATA_DIR) / "env_forest";

#define REQUIRE_DATA(p) \
  if (!fs::exists(p)) GTEST_SKIP() << "real data not found: " << (p).string()

TEST(UrdfImport, TreeZeroHasThirteenCylindersPlacedByItsJoints) {
  const fs::path f = kForestDir / "aerial_gym_trees" / "tree_0.urdf";
  REQUIRE_DATA(f);
  const auto parts = read_urdf(f.string());
  ASSERT_EQ(parts.size(), 13u);
  for (const auto& p : parts) ASSERT_TRUE(std::holds_alternative<Cylinder>(p.shape)) << p.name;
  // branch_0 (the trunk): collision origin xyz (-1.387, -1.102, 3.640), rpy (0, 0.45296,
  // -2.47007), length 8.0967: its lower end is at the tree's origin, on the ground.
  const auto& trunk = std::get<Cylinder>(parts[0].shape);
  EXPECT_EQ(parts[0].name, "branch_0");
  EXPECT_NEAR(trunk.radius_m, 0.15013262370090905, 1e-15);
  const Eigen::Vector3d lower = trunk.center - 0.5 * trunk.height_m * trunk.axis;
  EXPECT_NEAR(lower.norm(), 0.0, 1e-3);
  EXPECT_NEAR(trunk.axis.z(), std::cos(0.4529569928857762), 1e-12);
  // branch_1 sits at joint_0_1's origin (its collision origin is the identity) with its
  // axis = Rz(-0.959) Ry(1.3044) Rx(1.0307) z.
  const auto& b1 = std::get<Cylinder>(parts[1].shape);
  EXPECT_NEAR(
      (b1.center - Eigen::Vector3d(-2.5432021764851758, -2.8340914590452395, 5.298900423929498))
          .norm(),
      0, 1e-12);
  const Eigen::Vector3d axis = (Eigen::AngleAxisd(-0.9590427431967431, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(1.3044249575014595, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(1.0307131364332076, Eigen::Vector3d::UnitX())) *
                               Eigen::Vector3d::UnitZ();
  EXPECT_NEAR((b1.axis - axis).norm(), 0, 1e-12);
  EXPECT_NEAR(b1.height_m, 2.86699736879474, 1e-15);
}

TEST(UrdfImport, FolderGivesAForestCourseOfAllKindsOfTrees) {
  const fs::path dir = kForestDir / "aerial_gym_trees";
  REQUIRE_DATA(dir);
  ImportOptions io;
  io.seed = 4;
  const Scene s = import_scene(dir.string(), io);
  EXPECT_EQ(s.start, Eigen::Vector3d(0, 0, 1.5));
  EXPECT_EQ(s.goal, Eigen::Vector3d(50, 0, 1.5));
  ASSERT_GT(s.obstacles.size(), 13u * 20);
  EXPECT_EQ(s.obstacles.size() % 13, 0u);  // whole trees only
  for (const auto& o : s.obstacles) {
    EXPECT_GE(distance_to_shape(o.shape, s.start), 2.0 - 1e-9) << o.name;
    EXPECT_GE(distance_to_shape(o.shape, s.goal), 2.0 - 1e-9) << o.name;
  }
  // Trees are used in file order: tree_0, tree_1, tree_2, ... (natural order, not tree_10).
  EXPECT_EQ(s.obstacles[0].name.rfind("tree_0@", 0), 0u) << s.obstacles[0].name;
  EXPECT_EQ(s.obstacles[13].name.rfind("tree_1@", 0), 0u) << s.obstacles[13].name;
  EXPECT_EQ(s.obstacles[26].name.rfind("tree_2@", 0), 0u) << s.obstacles[26].name;
  // Reproducible, and the written file reads back to the same text.
  const std::string text = scene_to_text(s, "x.yaml");
  EXPECT_EQ(text, scene_to_text(import_scene(dir.string(), io), "x.yaml"));
  EXPECT_EQ(scene_to_text(parse_scene(text, "x.yaml"), "x.yaml"), text);
}

TEST(UrdfImport, AllHundredTreesParse) {
  const fs::path dir = kForestDir / "aerial_gym_trees";
  REQUIRE_DATA(dir);
  std::size_t cylinders = 0;
  for (int i = 0; i < 100; ++i)
    cylinders += read_urdf((dir / ("tree_" + std::to_string(i) + ".urdf")).string()).size();
  EXPECT_EQ(cylinders, 1300u);
}

TEST(SdfImport, Px4ForestHasThirtyTreeStandIns) {
  const fs::path f = kForestDir / "px4_forest.sdf";
  REQUIRE_DATA(f);
  const Scene s = import_scene(f.string());
  ASSERT_EQ(s.obstacles.size(), 30u);
  int oaks = 0;
  Eigen::AlignedBox2d extent;
  for (const auto& o : s.obstacles) {
    const auto& c = std::get<Cylinder>(o.shape);
    extent.extend(c.center.head<2>());
    oaks += o.name.find("Oak Tree") != std::string::npos;
    EXPECT_NEAR(c.center.z() - 0.5 * c.height_m, 0.0, 1e-12);
  }
  EXPECT_EQ(oaks, 25);
  // The README: trees within x -18.8..21.3 m, y -9.6..33.4 m.
  EXPECT_NEAR(extent.min().x(), -18.8, 0.05);
  EXPECT_NEAR(extent.max().x(), 21.3, 0.05);
  EXPECT_NEAR(extent.min().y(), -9.6, 0.05);
  EXPECT_NEAR(extent.max().y(), 33.4, 0.05);
  // "Pine Tree_11" at pose 10.0031 4.69601 is an Oak Tree by its URI.
  EXPECT_NE(s.obstacles[0].name.find("Pine Tree_11 (Oak Tree stand-in)"), std::string::npos)
      << s.obstacles[0].name;
  EXPECT_NEAR(std::get<Cylinder>(s.obstacles[0].shape).center.x(), 10.0031, 1e-12);
  EXPECT_GT((s.goal - s.start).norm(), 40.0);
}

TEST(UrdfImport, MalformedFilesNameFileAndLine) {
  const fs::path dir =
      fs::temp_directory_path() / ("kestrel_import_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto expect_error = [&](const std::string& text, const std::string& expected) {
    const fs::path f = dir / "bad.urdf";
    std::ofstream(f) << text;
    try {
      read_urdf(f.string());
      ADD_FAILURE() << "no error for " << text;
    } catch (const kestrel::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  expect_error(
      "<robot><link name=\"a\"><collision>\n<geometry><cylinder radius=\"-1\" "
      "length=\"2\"/></geometry>"
      "</collision></link></robot>",
      "bad.urdf:1: <cylinder> 'radius' must be > 0 (got -1)");
  expect_error(
      "<robot>\n<link name=\"a\">\n<collision><geometry><mesh "
      "filename=\"x.dae\"/></geometry></collision></link></robot>",
      "bad.urdf:3: link 'a': <mesh> collisions are not supported");
  expect_error("<robot>\n<link name=\"a\">\n</robot>", "bad.urdf:3: XML: </robot> closes <link>");
  fs::remove_all(dir);
}

}  // namespace
