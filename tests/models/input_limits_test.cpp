// The readers' bounds and strictness (executive/base/strict_yaml.hpp, input_limits.hpp,
// models/scene/mesh_check.hpp, the iterative XML reader in models/scene/import.cpp,
// models/trajectory): each case is an input that crashed, hung or was silently
// misread before.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "executive/base/error.hpp"
#include "executive/base/params.hpp"
#include "executive/base/strict_yaml.hpp"
#include "models/collision/collision_world.hpp"
#include "models/scene/import.hpp"
#include "models/scene/mesh_check.hpp"
#include "models/scene/scene.hpp"
#include "models/trajectory/trajectory.hpp"

namespace kestrel {
namespace {

namespace km = kestrel::models;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// ---- strict YAML --------------------------------------------------------------------------
TEST(StrictYaml, ADuplicateKeyNamesBothLines) {
  EXPECT_EQ(
      error_of([] { load_yaml_strict("a: 1\nspeed_mps: 6.78\nb: 2\nspeed_mps: 3\n", "f.yaml"); }),
      "f.yaml:4: key 'speed_mps' given twice (first at line 2)");
}

TEST(StrictYaml, DuplicatesAreFoundInFlowMapsAndListsOfMaps) {
  EXPECT_EQ(error_of([] { load_yaml_strict("o:\n  - {radius: 1, radius: -1}\n", "s.yaml"); }),
            "s.yaml:2: key 'radius' given twice (first at line 2)");
}

TEST(StrictYaml, ANonScalarKeyIsRefusedWithItsLine) {
  EXPECT_EQ(error_of([] { load_yaml_strict("a: 1\n[x, y]: 2\n", "k.yaml"); }),
            "k.yaml:2: a map key must be a plain value (got a list)");
}

TEST(StrictYaml, DeepNestingIsRefusedBeforeParsing) {
  const std::string brackets(4'000'000, '[');
  EXPECT_EQ(error_of([&] { load_yaml_strict(brackets, "b.yaml"); }),
            "b.yaml:1: YAML nested deeper than 64 levels (refused before parsing)");
  std::string dashes;
  for (int i = 0; i < 100; ++i) dashes += "- ";
  EXPECT_NE(error_of([&] {
              load_yaml_strict("a: 1\n" + dashes + "x\n", "d.yaml");
            }).find("d.yaml:2: YAML nested deeper"),
            std::string::npos);
}

TEST(StrictYaml, BracketsInsideQuotesAndCommentsAndPlainWordsDoNotCount) {
  const std::string many(200, '[');
  const YAML::Node n = load_yaml_strict(
      "a: \"" + many + "\"\nb: '" + many + "'\n# " + many + "\nc: x" + many + "\n", "q.yaml");
  EXPECT_EQ(n["a"].Scalar(), many);
  EXPECT_EQ(n["c"].Scalar(), "x" + many);
}

TEST(StrictYaml, NestingWithinTheLimitIsRead) {
  const YAML::Node n = load_yaml_strict(std::string(60, '[') + std::string(60, ']'), "ok.yaml");
  EXPECT_TRUE(n.IsSequence());
}

TEST(StrictYaml, AnAliasBombIsRefused) {
  const std::string bomb =
      "a: &a [x, x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
      "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: [*c, *c, *c, *c, *c, *c, *c, *c]\n";
  EXPECT_NE(error_of([&] { load_yaml_strict(bomb, "a.yaml"); }).find("a.yaml: YAML aliases expand"),
            std::string::npos);
}

TEST(StrictYaml, ParamsAndSetOverlaysAreStrict) {
  EXPECT_EQ(error_of([] { Params::from_text("w: {a: 1, a: 2}\n", "p.yaml"); }),
            "p.yaml:1: key 'a' given twice (first at line 1)");
  Params p = Params::from_text("w: {a: 1}\n", "p.yaml", "task");
  EXPECT_EQ(error_of([&] { p.set_from_string("w.b", "{x: 1, x: 2}"); }),
            "--set w.b:1: key 'x' given twice (first at line 1)");
  p.set_from_string("w.b", "[unbalanced");  // not YAML: kept as the string given
  EXPECT_EQ(p.get_string("w.b"), "[unbalanced");
}

// ---- scenes -------------------------------------------------------------------------------
const char* kHead = "start: [0, 0, 1]\ngoal: [20, 0, 1]\nobstacles:\n";

TEST(SceneLimits, HugeCoordinatesAndLengthsAreRefusedWithFileLineAndKey) {
  EXPECT_EQ(
      error_of([] {
        km::parse_scene(std::string(kHead) +
                            "  - {type: cylinder, center: [10, 0, 1e300], "
                            "radius: 0.5, height: 4}\n",
                        "c.yaml");
      }),
      "c.yaml:4: obstacle 0 (cylinder): 'center' must hold numbers within +-1e+06 (got [10, 0, "
      "1e300])");
  EXPECT_EQ(error_of([] {
              km::parse_scene(std::string(kHead) +
                                  "  - {type: sphere, center: [1, 0, 0], "
                                  "radius: 2e6}\n",
                              "r.yaml");
            }),
            "r.yaml:4: obstacle 0 (sphere): 'radius' must be within +-1e+06 (got 2e6)");
  EXPECT_EQ(error_of([] {
              km::parse_scene(std::string(kHead) +
                                  "  - {type: sphere, center: [1, 0, 0], "
                                  "radius: 1e-300}\n",
                              "t.yaml");
            }),
            "t.yaml:4: obstacle 0 (sphere): 'radius' must be >= 0.000001 m (got 1e-300)");
}

TEST(SceneLimits, CollisionWorldRefusesAHugeSceneMadeInCode) {
  km::Scene s;
  s.name = "made";
  km::Sphere far;
  far.center = Eigen::Vector3d(1e300, 0, 0);
  s.obstacles.push_back({far, 0, ""});
  EXPECT_EQ(error_of([&] { km::CollisionWorld w(s); }),
            "scene 'made': obstacle 0 (sphere): a point or length beyond +-4e6 m or not finite");
}

// ---- meshes -------------------------------------------------------------------------------
class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("kestrel_mesh_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::filesystem::path dir_;
};

const char* kTetraStl =
    "solid t\n"
    " facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
    "  endloop\n endfacet\n"
    " facet normal 0 -1 0\n  outer loop\n   vertex 0 0 0\n   vertex 0 0 1\n   vertex 1 0 0\n"
    "  endloop\n endfacet\n"
    "endsolid t\n";

TEST_F(MeshFiles, AsciiAndBinaryStlAreReadToTheSameTriangles) {
  std::vector<Eigen::Vector3d> v1, v2;
  std::vector<Eigen::Vector3i> t1, t2;
  km::read_mesh_file(write("a.stl", kTetraStl), &v1, &t1);
  // The same two triangles as binary STL: 80-byte header, count, 50 bytes per triangle.
  std::string bin(80, ' ');
  const std::uint32_t count = 2;
  bin.append(reinterpret_cast<const char*>(&count), 4);
  const float tris[2][12] = {{0, 0, -1, 0, 0, 0, 1, 0, 0, 0, 1, 0},
                             {0, -1, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0}};
  for (const auto& t : tris) {
    bin.append(reinterpret_cast<const char*>(t), sizeof t);
    bin.append(2, '\0');
  }
  km::read_mesh_file(write("b.stl", bin), &v2, &t2);
  ASSERT_EQ(t1.size(), 2u);
  ASSERT_EQ(t2.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(v1[t1[k][c]], v2[t2[k][c]]);
  EXPECT_EQ(v1[t1[1][1]], Eigen::Vector3d(0, 0, 1));
}

TEST_F(MeshFiles, FormatsOtherThanObjAndStlAreRefusedBeforeAssimp) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> t;
  const std::string off = write("x.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n");
  EXPECT_EQ(error_of([&] { km::read_mesh_file(off, &v, &t); }),
            off +
                ": mesh format '.off' is not accepted (OBJ and STL only: other assimp "
                "importers crash or hang on malformed files)");
  const std::string ply = write("x.stl", "ply\nformat ascii 1.0\nelement ver");
  EXPECT_EQ(error_of([&] { km::read_mesh_file(ply, &v, &t); }),
            ply + ": neither an ASCII STL ('solid ...') nor a binary STL");
  const std::string off_obj = write("o.obj", "OFF\n3 1 0\n");
  EXPECT_EQ(error_of([&] { km::read_mesh_file(off_obj, &v, &t); }),
            off_obj +
                ":1: unknown OBJ statement 'OFF' (known: v, vt, vn, f, l, p, o, g, s, "
                "usemtl, mtllib, #)");
}

TEST_F(MeshFiles, BrokenObjAndStlAreRefusedWithTheLine) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> t;
  const std::string garbage =
      write("g.obj", std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\0\xff\n", 28) + "f 1 2 3\n");
  EXPECT_EQ(error_of([&] { km::read_mesh_file(garbage, &v, &t); }),
            garbage + ":3: not a text mesh file (control byte 0)");
  const std::string index = write("i.obj", "v 0 0 0\nv 1 0 0\nf 1 2 -2\nf 1 2 4\n");
  EXPECT_EQ(error_of([&] { km::read_mesh_file(index, &v, &t); }),
            index + ":4: face index 4 names no vertex (2 declared so far)");
  const std::string cut = write("c.stl", std::string(kTetraStl).substr(0, 60));
  EXPECT_NE(error_of([&] { km::read_mesh_file(cut, &v, &t); }).find("ASCII STL:"),
            std::string::npos);
  std::string short_bin(84, '\0');
  short_bin[80] = 5;  // 5 triangles announced, none there
  const std::string sb = write("s.stl", short_bin + std::string(10, '\0'));
  EXPECT_EQ(error_of([&] { km::read_mesh_file(sb, &v, &t); }),
            sb + ": binary STL of 5 triangles must be 334 bytes (got 94)");
}

// ---- URDF / SDF ---------------------------------------------------------------------------
const char* kLink =
    "<link name=\"a\"><collision><geometry><sphere radius=\"1\"/></geometry></collision></link>";

TEST(UrdfReader, HundredThousandNestedElementsAreReadWithoutRecursion) {
  std::string text = std::string("<robot name=\"r\">") + kLink;
  for (int i = 0; i < 100000; ++i) text += "<x>";
  for (int i = 0; i < 100000; ++i) text += "</x>";
  text += "</robot>";
  const auto obstacles = km::parse_urdf(text, "deep.urdf");
  ASSERT_EQ(obstacles.size(), 1u);
  EXPECT_EQ(std::get<km::Sphere>(obstacles[0].shape).radius_m, 1.0);
}

TEST(UrdfReader, LineNumbersAreRightDeepIntoALongFile) {
  std::string text = "<robot name=\"r\">\n";
  for (int i = 0; i < 200000; ++i) text += "<!-- line -->\n";
  text += std::string(kLink) + "\n<bad attr=1/>\n</robot>\n";
  EXPECT_EQ(error_of([&] { km::parse_urdf(text, "long.urdf"); }),
            "long.urdf:200003: XML: expected a quoted value");
}

TEST(UrdfReader, NumbersAreCheckedAndTheFileNamed) {
  const std::string text = std::string("<robot name=\"r\">\n<link name=\"a\"><collision>\n") +
                           "<origin xyz=\"0 0 1e300\"/>\n<geometry><sphere radius=\"1\"/>" +
                           "</geometry></collision></link></robot>";
  EXPECT_EQ(error_of([&] { km::parse_urdf(text, "n.urdf"); }),
            "n.urdf:2: origin xyz: expected 3 finite numbers within +-1e6 (got '0 0 1e300')");
}

TEST(UrdfReader, AFolderSortsAHugeTreeNumberWithoutConverting) {
  const auto dir = std::filesystem::temp_directory_path() / "kestrel_urdf_names";
  std::filesystem::create_directories(dir);
  const std::string tree = std::string("<robot name=\"t\">") + kLink + "</robot>";
  for (const char* n : {"tree_99999999999999999999.urdf", "tree_2.urdf", "tree_10.urdf"})
    std::ofstream(dir / n) << tree;
  km::ImportOptions io;
  io.density_per_m2 = 0.05;
  const km::Scene s = km::import_scene(dir.string(), io);
  std::filesystem::remove_all(dir);
  // Models are used in natural order (one obstacle each): tree_2, tree_10, the huge one.
  ASSERT_GE(s.obstacles.size(), 3u);
  EXPECT_EQ(s.obstacles[0].name.rfind("tree_2@", 0), 0u);
  EXPECT_EQ(s.obstacles[1].name.rfind("tree_10@", 0), 0u);
  EXPECT_EQ(s.obstacles[2].name.rfind("tree_99999999999999999999@", 0), 0u);
}

TEST(SdfReader, AHugePoseIsRefused) {
  EXPECT_EQ(error_of([] {
              km::parse_sdf(
                  "<sdf><world name=\"w\">\n<include><uri>model://Oak Tree</uri>"
                  "<pose>1e300 0 0 0 0 0</pose></include></world></sdf>",
                  "w.sdf");
            }),
            "w.sdf:2: <pose>: expected 6 finite numbers within +-1e6 (got '1e300 0 0 0 0 0')");
}

// ---- trajectories -------------------------------------------------------------------------
TEST(TrajectoryLimits, HugePositionsAndSpansAreRefusedWithTheLine) {
  EXPECT_EQ(
      error_of([] { km::parse_trajectory("0 0 0 1 0 0 0 1\n0.1 1e20 0 1 0 0 0 1\n", "p.tum"); }),
      "p.tum:2: column 2 (tx): must be within +-1e6 (got '1e20')");
  EXPECT_EQ(error_of([] {
              km::parse_trajectory("-4500000000 0 0 1 0 0 0 1\n4500000000 1 0 1 0 0 0 1\n",
                                   "s.tum");
            }),
            "s.tum:2: the trajectory spans more than 1e7 s from its first sample (refused: times "
            "are integer ns)");
  EXPECT_NE(error_of([] {
              km::parse_trajectory(
                  "-9000000000000000000,0,0,1,1,0,0,0\n"
                  "9000000000000000000,1,0,1,1,0,0,0\n",
                  "e.csv", km::TrajectoryFormat::kEuroc);
            }).find("e.csv:2: the trajectory spans more than 1e7 s"),
            std::string::npos);
}

TEST(TrajectoryLimits, AKilledRunsCutLastLineIsSkippedWithANote) {
  const km::Trajectory t =
      km::parse_trajectory("t_s,px,py,pz\n0,0,0,1\n0.1,1,0,1\n0.2,2,0", "r.csv");
  EXPECT_EQ(t.samples.size(), 2u);
  ASSERT_EQ(t.notes.size(), 1u);
  EXPECT_EQ(t.notes[0], "last line 4 is cut (no newline) and does not parse; skipped");
  // A malformed line that is not the cut last one is still an error.
  EXPECT_NE(error_of([] {
              km::parse_trajectory("t_s,px,py,pz\n0,0,0\n0.1,1,0,1\n", "m.csv");
            }).find("m.csv:2: expected 4 comma-separated values"),
            std::string::npos);
}

}  // namespace
}  // namespace kestrel
