#pragma once
// The world: obstacles as primitives (cylinder, box, sphere, capsule) and triangle meshes,
// plus start, goal, bounds and an optional ground plane. One description feeds the depth
// renderer (Embree) and the collision checks (FCL). World frame ENU, metres.
//
// File format: docs/file-formats.md ("Scene"). Errors name file, line, obstacle index,
// key and value (ConfigError -> exit code 2).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace kestrel::models {

struct Cylinder {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // middle of the axis segment
  double radius_m = 0.5;
  double height_m = 1.0;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit
};
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Ones();                 // full edge lengths
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // box -> world
};
struct Sphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius_m = 0.5;
};
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // segment end points
  Eigen::Vector3d b = Eigen::Vector3d::UnitZ();
  double radius_m = 0.1;
};
// A triangle mesh already placed in the world (pose and scale applied at load).
struct TriangleMesh {
  std::string path;  // as written in the scene file (relative to it)
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  // The placement as written in the file (world = position + orientation * (scale .* v)),
  // kept so save_scene() writes the mesh back by path and pose.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  std::string resolved_path;  // the file actually read (scene dir / path)
};

using Shape = std::variant<Cylinder, Box, Sphere, Capsule, TriangleMesh>;

struct Obstacle {
  Shape shape;
  int source_line = 0;  // line in the scene file (0 when generated)
  std::string name;     // optional label ("tree_3/branch_2"), written back when set
};

// A goal that moves along a circular arc in the horizontal plane (the corridor scene):
// the arc runs from the start's angle about `center_m` to the goal's angle, turning
// counterclockwise (left, seen from above) or clockwise; the flight's goal task moves a
// goal point along it ahead of the vehicle (plugins/goal). The scene's `goal` stays the
// end point (the reached criterion). File: `goal_arc: {center_m: [x, y], turn: left}`.
struct GoalArc {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  bool counterclockwise = true;  // turn: left
};

struct Scene {
  std::string name;
  std::vector<Obstacle> obstacles;
  Eigen::Vector3d start = Eigen::Vector3d(0, 0, 1);
  Eigen::Vector3d goal = Eigen::Vector3d(10, 0, 1);
  // False only in a scene loaded for verification that leaves them out (SceneUse::kVerify);
  // start and goal then keep their defaults above and mean nothing.
  bool has_start = true;
  bool has_goal = true;
  double start_yaw_rad = 0.0;
  Eigen::AlignedBox3d bounds{Eigen::Vector3d(-100, -100, -1), Eigen::Vector3d(100, 100, 20)};
  bool ground_plane = true;
  double ground_z_m = 0.0;
  std::string description;          // free text: how the scene was made (generator, seed, ...)
  std::optional<GoalArc> goal_arc;  // only for a goal that moves along an arc
};

// What a scene is read for. A flight (kestrel run, eval, every plugin) needs `start` and
// `goal`; a scene written only to check logged runs against (kestrel verify) may leave
// them out (and then cannot have a goal_arc).
enum class SceneUse { kFlight, kVerify };

// Loads a scene file (YAML, strict: executive/base/strict_yaml.hpp); meshes are read
// relative to the file. Every number must lie within +-kMaxCoordinateM
// (executive/base/input_limits.hpp), lengths >= 1e-6 m, mesh vertices within it after
// placement. Throws ConfigError.
Scene load_scene(const std::string& path, SceneUse use = SceneUse::kFlight);
// Parses scene text; `path` is used for messages and to resolve mesh paths.
Scene parse_scene(const std::string& yaml_text, const std::string& path,
                  SceneUse use = SceneUse::kFlight);
// Writes a scene file that load_scene() reads back to the same scene (meshes by path).
void save_scene(const Scene& scene, const std::string& path);
// The text save_scene() writes (mesh paths made relative to `path`'s folder). Numbers are
// written in the shortest form that reads back to the same double, so the same scene
// always gives the same bytes.
std::string scene_to_text(const Scene& scene, const std::string& path);

// Axis-aligned bounding box of one obstacle.
Eigen::AlignedBox3d bounding_box(const Shape& shape);
// Exact Euclidean distance from a point to a primitive's surface (negative inside),
// for tests and cross-checks; meshes: unsigned distance to the nearest triangle.
double distance_to_shape(const Shape& shape, const Eigen::Vector3d& p);
const char* shape_kind(const Shape& shape);  // "cylinder", "box", ...

// Parses a mesh file (OBJ or STL, checked strictly first: mesh_check.hpp) into
// vertices/triangles in the file's own frame, unplaced. Throws ConfigError naming the file.
void read_mesh_file(const std::string& path, std::vector<Eigen::Vector3d>* vertices,
                    std::vector<Eigen::Vector3i>* triangles);
// The same from the file's bytes (`path` gives the format by its extension and names it
// in messages).
void read_mesh_bytes(const std::string& bytes, const std::string& path,
                     std::vector<Eigen::Vector3d>* vertices,
                     std::vector<Eigen::Vector3i>* triangles);
// Applies mesh.position/orientation/scale to raw file vertices.
void place_mesh(TriangleMesh* mesh, const std::vector<Eigen::Vector3d>& file_vertices);

}  // namespace kestrel::models
