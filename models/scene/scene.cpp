#include "models/scene/scene.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"
#include "executive/base/strict_yaml.hpp"
#include "models/scene/mesh_check.hpp"

namespace kestrel::models {
namespace {

namespace fs = std::filesystem;

// Lengths below this (m) are refused: FCL's GJK/EPA degenerate on them.
constexpr double kMinLengthM = 1e-6;

std::string num_limit() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", kMaxCoordinateM);
  return buf;
}

int line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;
}

// A node as the user wrote it, for "(got ...)".
std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out.SetMapFormat(YAML::Flow);
  out.SetSeqFormat(YAML::Flow);
  out << node;
  return out.c_str();
}

// Reads one map (the top level or one obstacle) and names file, line, obstacle and key
// in every error.
class MapReader {
 public:
  MapReader(const std::string& file, const YAML::Node& map, int obstacle_index, std::string kind)
      : file_(file), map_(map), obstacle_index_(obstacle_index), kind_(std::move(kind)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    const YAML::Node n = key.empty() ? YAML::Node() : map_[key];
    const int line = n.IsDefined() ? line_of(n) : line_of(map_);
    std::string where = file_ + ":" + std::to_string(line) + ": ";
    if (obstacle_index_ >= 0) {
      where += "obstacle " + std::to_string(obstacle_index_);
      if (!kind_.empty()) where += " (" + kind_ + ")";
      where += ": ";
    }
    if (!key.empty()) where += "'" + key + "' ";
    throw ConfigError(where + message);
  }
  [[noreturn]] void fail_value(const std::string& key, const std::string& message) const {
    fail(key, message + " (got " + describe(map_[key]) + ")");
  }

  bool has(const std::string& key) const {
    const YAML::Node n = map_[key];
    return n.IsDefined() && !n.IsNull();
  }
  YAML::Node node(const std::string& key) const { return map_[key]; }

  double number(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    const YAML::Node n = map_[key];
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) fail_value(key, "must be a number");
    if (!std::isfinite(v)) fail_value(key, "must be finite");
    if (!within(v, kMaxCoordinateM)) fail_value(key, "must be within +-" + num_limit());
    return v;
  }
  double number(const std::string& key, double fallback) const {
    return has(key) ? number(key) : fallback;
  }
  double positive(const std::string& key) const {
    const double v = number(key);
    if (!(v > 0)) fail_value(key, "must be > 0");
    if (v < kMinLengthM) fail_value(key, "must be >= " + std::to_string(kMinLengthM) + " m");
    return v;
  }
  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    bool v = false;
    const YAML::Node n = map_[key];
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
      fail_value(key, "must be true or false");
    return v;
  }
  std::string text(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    const YAML::Node n = map_[key];
    if (!n.IsScalar()) fail_value(key, "must be a string");
    return n.Scalar();
  }
  std::vector<double> numbers(const std::string& key, std::size_t count) const {
    if (!has(key)) fail(key, "is missing");
    const YAML::Node n = map_[key];
    const std::string want = "must be a list of " + std::to_string(count) + " numbers";
    if (!n.IsSequence() || n.size() != count) fail_value(key, want);
    std::vector<double> out;
    for (const auto& item : n) {
      double v = 0;
      if (!item.IsScalar() || !YAML::convert<double>::decode(item, v)) fail_value(key, want);
      if (!std::isfinite(v)) fail_value(key, "must hold finite numbers");
      if (!within(v, kMaxCoordinateM)) fail_value(key, "must hold numbers within +-" + num_limit());
      out.push_back(v);
    }
    return out;
  }
  Eigen::Vector3d vec3(const std::string& key) const {
    const auto v = numbers(key, 3);
    return {v[0], v[1], v[2]};
  }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback) const {
    return has(key) ? vec3(key) : fallback;
  }
  Eigen::Vector3d positive_vec3(const std::string& key) const {
    const Eigen::Vector3d v = vec3(key);
    if (!(v.minCoeff() > 0)) fail_value(key, "must hold numbers > 0");
    if (v.minCoeff() < kMinLengthM)
      fail_value(key, "must hold numbers >= " + std::to_string(kMinLengthM) + " m");
    return v;
  }
  Eigen::Vector3d unit_vec3(const std::string& key, const Eigen::Vector3d& fallback) const {
    if (!has(key)) return fallback;
    const Eigen::Vector3d v = vec3(key);
    if (!(v.norm() > 1e-12)) fail_value(key, "must not be the zero vector");
    // Normalise only what is not unit already, so load(save(x)) == x bit for bit.
    return std::abs(v.norm() - 1) < 1e-12 ? v : v.normalized();
  }
  // `yaw_rad: a` (about world z) or `quaternion_wxyz: [w, x, y, z]`, not both.
  Eigen::Quaterniond orientation() const {
    if (has("yaw_rad") && has("quaternion_wxyz"))
      fail("quaternion_wxyz", "conflicts with 'yaw_rad' (give one orientation)");
    if (has("quaternion_wxyz")) {
      const auto q = numbers("quaternion_wxyz", 4);
      Eigen::Quaterniond out(q[0], q[1], q[2], q[3]);
      if (!(out.norm() > 1e-12)) fail_value("quaternion_wxyz", "must not be zero");
      return std::abs(out.norm() - 1) < 1e-12 ? out : out.normalized();
    }
    return Eigen::Quaterniond(Eigen::AngleAxisd(number("yaw_rad", 0.0), Eigen::Vector3d::UnitZ()));
  }
  void only_keys(const std::set<std::string>& allowed) const {
    for (const auto& kv : map_) {
      const std::string key = kv.first.Scalar();
      if (allowed.count(key) == 0) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        throw ConfigError(file_ + ":" + std::to_string(line_of(kv.first)) + ": " +
                          (obstacle_index_ >= 0
                               ? "obstacle " + std::to_string(obstacle_index_) +
                                     (kind_.empty() ? "" : " (" + kind_ + ")") + ": "
                               : std::string()) +
                          "unknown key '" + key + "' (known: " + list + ")");
      }
    }
  }

 private:
  const std::string& file_;
  YAML::Node map_;
  int obstacle_index_;
  std::string kind_;
};

Obstacle parse_obstacle(const std::string& file, const YAML::Node& node, int index) {
  if (!node.IsMap())
    throw ConfigError(file + ":" + std::to_string(line_of(node)) + ": obstacle " +
                      std::to_string(index) + ": must be a map with a 'type' (got " +
                      describe(node) + ")");
  MapReader r(file, node, index, "");
  const std::string type = r.text("type");
  MapReader o(file, node, index, type);
  Obstacle obstacle;
  obstacle.source_line = line_of(node);
  if (o.has("name")) obstacle.name = o.text("name");
  if (type == "cylinder") {
    o.only_keys({"type", "name", "center", "radius", "height", "axis"});
    Cylinder c;
    c.center = o.vec3("center");
    c.radius_m = o.positive("radius");
    c.height_m = o.positive("height");
    c.axis = o.unit_vec3("axis", Eigen::Vector3d::UnitZ());
    obstacle.shape = c;
  } else if (type == "box") {
    o.only_keys({"type", "name", "center", "size", "yaw_rad", "quaternion_wxyz"});
    Box b;
    b.center = o.vec3("center");
    b.size_m = o.positive_vec3("size");
    b.orientation = o.orientation();
    obstacle.shape = b;
  } else if (type == "sphere") {
    o.only_keys({"type", "name", "center", "radius"});
    Sphere s;
    s.center = o.vec3("center");
    s.radius_m = o.positive("radius");
    obstacle.shape = s;
  } else if (type == "capsule") {
    o.only_keys({"type", "name", "a", "b", "radius"});
    Capsule c;
    c.a = o.vec3("a");
    c.b = o.vec3("b");
    c.radius_m = o.positive("radius");
    obstacle.shape = c;
  } else if (type == "mesh") {
    o.only_keys({"type", "name", "path", "position", "yaw_rad", "quaternion_wxyz", "scale"});
    TriangleMesh m;
    m.path = o.text("path");
    m.position = o.vec3("position", Eigen::Vector3d::Zero());
    m.orientation = o.orientation();
    if (o.has("scale")) {
      if (o.node("scale").IsSequence()) {
        m.scale = o.positive_vec3("scale");
      } else {
        m.scale = Eigen::Vector3d::Constant(o.positive("scale"));
      }
    }
    const fs::path base = fs::path(file).parent_path();
    const fs::path resolved = fs::path(m.path).is_absolute() ? fs::path(m.path) : base / m.path;
    m.resolved_path = resolved.lexically_normal().string();
    std::vector<Eigen::Vector3d> raw;
    try {
      read_mesh_file(m.resolved_path, &raw, &m.triangles);
    } catch (const ConfigError& e) {
      o.fail("path", std::string("cannot be read: ") + e.what() + " (got " + m.path + ")");
    }
    place_mesh(&m, raw);
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      if (!(m.vertices[i].cwiseAbs().maxCoeff() <= kMaxCoordinateM))
        o.fail("path", "vertex " + std::to_string(i) + " lies beyond +-" + num_limit() +
                           " m after position, orientation and scale (got " + m.path + ")");
    obstacle.shape = std::move(m);
  } else {
    r.fail_value("type", "must be one of cylinder, box, sphere, capsule, mesh");
  }
  return obstacle;
}

// Shortest text that reads back to the same double.
std::string num(double v) {
  if (v == 0) return "0";  // also turns -0 into 0
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}
std::string vec(const Eigen::Vector3d& v) {
  return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]";
}

// A YAML scalar that reads back as the same string (quoted when it needs to be).
std::string yaml_quoted(const std::string& s) {
  YAML::Emitter out;
  out << YAML::DoubleQuoted << s;
  return out.c_str();
}

std::string orientation_text(const Eigen::Quaterniond& q) {
  // A pure yaw is written as yaw_rad (readable); anything else as a quaternion.
  Eigen::Quaterniond n = std::abs(q.norm() - 1) < 1e-12 ? q : q.normalized();
  if (n.w() < 0) n.coeffs() *= -1;
  if (n.x() == 0 && n.y() == 0) {
    const double yaw = 2 * std::atan2(n.z(), n.w());
    const Eigen::Quaterniond back(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    if (back.coeffs() == n.coeffs()) return yaw == 0 ? "" : ", yaw_rad: " + num(yaw);
  }
  return ", quaternion_wxyz: [" + num(n.w()) + ", " + num(n.x()) + ", " + num(n.y()) + ", " +
         num(n.z()) + "]";
}

std::string obstacle_text(const Obstacle& o, const fs::path& out_dir) {
  std::string name = o.name.empty() ? "" : ", name: " + yaml_quoted(o.name);
  struct Writer {
    const std::string& name;
    const fs::path& out_dir;
    std::string operator()(const Cylinder& c) const {
      std::string s = "{type: cylinder" + name + ", center: " + vec(c.center) +
                      ", radius: " + num(c.radius_m) + ", height: " + num(c.height_m);
      if (c.axis != Eigen::Vector3d::UnitZ()) s += ", axis: " + vec(c.axis);
      return s + "}";
    }
    std::string operator()(const Box& b) const {
      return "{type: box" + name + ", center: " + vec(b.center) + ", size: " + vec(b.size_m) +
             orientation_text(b.orientation) + "}";
    }
    std::string operator()(const Sphere& s) const {
      return "{type: sphere" + name + ", center: " + vec(s.center) +
             ", radius: " + num(s.radius_m) + "}";
    }
    std::string operator()(const Capsule& c) const {
      return "{type: capsule" + name + ", a: " + vec(c.a) + ", b: " + vec(c.b) +
             ", radius: " + num(c.radius_m) + "}";
    }
    std::string operator()(const TriangleMesh& m) const {
      std::string path = m.path;
      if (!m.resolved_path.empty() && !fs::path(m.path).is_absolute()) {
        std::error_code ec;
        const fs::path rel =
            fs::relative(fs::absolute(m.resolved_path, ec), fs::absolute(out_dir, ec), ec);
        if (!ec && !rel.empty()) path = rel.string();
      }
      std::string s = "{type: mesh" + name + ", path: " + yaml_quoted(path) +
                      ", position: " + vec(m.position) + orientation_text(m.orientation);
      if (m.scale != Eigen::Vector3d::Ones()) {
        s += m.scale.x() == m.scale.y() && m.scale.y() == m.scale.z()
                 ? ", scale: " + num(m.scale.x())
                 : ", scale: " + vec(m.scale);
      }
      return s + "}";
    }
  };
  return std::visit(Writer{name, out_dir}, o.shape);
}

Eigen::Vector3d closest_on_segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

// Ericson, Real-Time Collision Detection 5.1.5: closest point on triangle abc to p.
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

void read_mesh_file(const std::string& path, std::vector<Eigen::Vector3d>* vertices,
                    std::vector<Eigen::Vector3i>* triangles) {
  if (!fs::is_regular_file(path)) throw ConfigError(path + ": no such file");
  read_mesh_bytes(read_file_limited(path, kMaxConfigFileBytes, "mesh file"), path, vertices,
                  triangles);
}

void read_mesh_bytes(const std::string& bytes, const std::string& path,
                     std::vector<Eigen::Vector3d>* vertices,
                     std::vector<Eigen::Vector3i>* triangles) {
  // Our own strict check first (format by extension and content), then assimp from
  // memory with its ValidateDataStructure step (mesh_check.hpp says why).
  const MeshFormat format = check_mesh_file(bytes, path);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFileFromMemory(
      bytes.data(), bytes.size(),
      aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_ValidateDataStructure,
      format == MeshFormat::kObj ? "obj" : "stl");
  if (scene == nullptr || scene->mRootNode == nullptr)
    throw ConfigError(path + ": not a readable mesh: " + importer.GetErrorString());
  vertices->clear();
  triangles->clear();
  // Walk the node tree so node transforms (rare in OBJ/STL) are honoured.
  struct Item {
    const aiNode* node;
    aiMatrix4x4 transform;
  };
  std::vector<Item> stack{{scene->mRootNode, scene->mRootNode->mTransformation}};
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    for (unsigned k = 0; k < item.node->mNumMeshes; ++k) {
      const aiMesh* mesh = scene->mMeshes[item.node->mMeshes[k]];
      const int base = static_cast<int>(vertices->size());
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D p = item.transform * mesh->mVertices[v];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
          throw ConfigError(path + ": vertex " + std::to_string(vertices->size()) +
                            " is not finite after the file's node transforms");
        vertices->emplace_back(p.x, p.y, p.z);
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines carry no surface
        for (unsigned k = 0; k < 3; ++k)
          if (face.mIndices[k] >= mesh->mNumVertices)
            throw ConfigError(path + ": face " + std::to_string(f) + " names vertex " +
                              std::to_string(face.mIndices[k]) + " of " +
                              std::to_string(mesh->mNumVertices));
        triangles->emplace_back(base + static_cast<int>(face.mIndices[0]),
                                base + static_cast<int>(face.mIndices[1]),
                                base + static_cast<int>(face.mIndices[2]));
      }
    }
    for (unsigned c = 0; c < item.node->mNumChildren; ++c)
      stack.push_back(
          {item.node->mChildren[c], item.transform * item.node->mChildren[c]->mTransformation});
  }
  if (triangles->empty()) throw ConfigError(path + ": the mesh has no triangles");
}

void place_mesh(TriangleMesh* mesh, const std::vector<Eigen::Vector3d>& file_vertices) {
  const Eigen::Matrix3d R = mesh->orientation.normalized().toRotationMatrix();
  mesh->vertices.resize(file_vertices.size());
  for (std::size_t i = 0; i < file_vertices.size(); ++i)
    mesh->vertices[i] = mesh->position + R * mesh->scale.cwiseProduct(file_vertices[i]);
}

Scene parse_scene(const std::string& yaml_text, const std::string& path, SceneUse use) {
  const YAML::Node root = load_yaml_strict(yaml_text, path);
  if (!root.IsMap())
    throw ConfigError(path + ":1: a scene file must be a YAML map (start, goal, obstacles, ...)");
  MapReader top(path, root, -1, "");
  top.only_keys({"name", "description", "start", "start_yaw_rad", "goal", "goal_arc", "bounds",
                 "ground_plane", "ground_z_m", "obstacles"});
  Scene scene;
  if (top.has("name")) scene.name = top.text("name");
  if (top.has("description")) scene.description = top.text("description");
  for (const char* key : {"start", "goal"})
    if (!top.has(key) && use == SceneUse::kFlight)
      top.fail(key,
               "is missing: a scene to fly (kestrel run, kestrel eval) needs 'start' and "
               "'goal'; only a scene for kestrel verify may leave them out");
  scene.has_start = top.has("start");
  scene.has_goal = top.has("goal");
  if (scene.has_start) scene.start = top.vec3("start");
  if (scene.has_goal) scene.goal = top.vec3("goal");
  scene.start_yaw_rad = top.number("start_yaw_rad", 0.0);
  scene.ground_plane = top.boolean("ground_plane", true);
  scene.ground_z_m = top.number("ground_z_m", 0.0);
  if (top.has("bounds")) {
    const YAML::Node b = root["bounds"];
    if (!b.IsMap()) top.fail_value("bounds", "must be a map {min: [x, y, z], max: [x, y, z]}");
    MapReader br(path, b, -1, "");
    br.only_keys({"min", "max"});
    const Eigen::Vector3d lo = br.vec3("min"), hi = br.vec3("max");
    if (!(lo.array() < hi.array()).all()) top.fail_value("bounds", "needs min < max on every axis");
    scene.bounds = Eigen::AlignedBox3d(lo, hi);
  }
  if (top.has("goal_arc")) {
    const YAML::Node a = root["goal_arc"];
    if (!a.IsMap())
      top.fail_value("goal_arc", "must be a map {center_m: [x, y], turn: left|right}");
    if (!scene.has_start || !scene.has_goal)
      top.fail("goal_arc", "needs 'start' and 'goal' (the arc runs from one to the other)");
    MapReader ar(path, a, -1, "");
    ar.only_keys({"center_m", "turn"});
    GoalArc arc;
    const auto c = ar.numbers("center_m", 2);
    arc.center_m = Eigen::Vector2d(c[0], c[1]);
    const std::string turn = ar.has("turn") ? ar.text("turn") : "left";
    if (turn != "left" && turn != "right") ar.fail_value("turn", "must be left or right");
    arc.counterclockwise = turn == "left";
    const double r_start = (scene.start.head<2>() - arc.center_m).norm();
    const double r_goal = (scene.goal.head<2>() - arc.center_m).norm();
    if (!(r_start > 1e-6))
      ar.fail_value("center_m", "must not be the start's position (the arc needs a radius)");
    if (std::abs(r_goal - r_start) > 1e-3 * r_start + 1e-3)
      ar.fail_value("center_m", "must be as far from the goal as from the start (start " +
                                    num(r_start) + " m, goal " + num(r_goal) +
                                    " m: not one circle)");
    scene.goal_arc = arc;
  }
  if (top.has("obstacles")) {
    const YAML::Node list = root["obstacles"];
    if (!list.IsSequence()) top.fail_value("obstacles", "must be a list");
    if (list.size() > kMaxItems)
      top.fail("obstacles", "more than " + std::to_string(kMaxItems) + " obstacles");
    int index = 0;
    for (const auto& item : list) scene.obstacles.push_back(parse_obstacle(path, item, index++));
  }
  return scene;
}

Scene load_scene(const std::string& path, SceneUse use) {
  return parse_scene(read_file_limited(path, kMaxConfigFileBytes, "scene file"), path, use);
}

std::string scene_to_text(const Scene& scene, const std::string& path) {
  const fs::path out_dir =
      fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  std::ostringstream out;
  out << "# Kestrel scene (format: docs/file-formats.md, \"Scene\"). Lengths in metres, world "
         "ENU.\n";
  if (!scene.name.empty()) out << "name: " << yaml_quoted(scene.name) << "\n";
  if (!scene.description.empty()) out << "description: " << yaml_quoted(scene.description) << "\n";
  if (scene.has_start) out << "start: " << vec(scene.start) << "\n";
  out << "start_yaw_rad: " << num(scene.start_yaw_rad) << "\n";
  if (scene.has_goal) out << "goal: " << vec(scene.goal) << "\n";
  if (scene.goal_arc)
    out << "goal_arc: {center_m: [" << num(scene.goal_arc->center_m.x()) << ", "
        << num(scene.goal_arc->center_m.y())
        << "], turn: " << (scene.goal_arc->counterclockwise ? "left" : "right") << "}\n";
  out << "bounds: {min: " << vec(scene.bounds.min()) << ", max: " << vec(scene.bounds.max())
      << "}\n";
  out << "ground_plane: " << (scene.ground_plane ? "true" : "false") << "\n";
  out << "ground_z_m: " << num(scene.ground_z_m) << "\n";
  if (scene.obstacles.empty()) {
    out << "obstacles: []\n";
  } else {
    out << "obstacles:\n";
    for (const auto& o : scene.obstacles) out << "  - " << obstacle_text(o, out_dir) << "\n";
  }
  return out.str();
}

void save_scene(const Scene& scene, const std::string& path) {
  const std::string text = scene_to_text(scene, path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw ConfigError(path + ": cannot write scene file");
  out << text;
  out.flush();
  if (!out) throw ConfigError(path + ": write failed");
}

const char* shape_kind(const Shape& shape) {
  struct Kind {
    const char* operator()(const Cylinder&) const { return "cylinder"; }
    const char* operator()(const Box&) const { return "box"; }
    const char* operator()(const Sphere&) const { return "sphere"; }
    const char* operator()(const Capsule&) const { return "capsule"; }
    const char* operator()(const TriangleMesh&) const { return "mesh"; }
  };
  return std::visit(Kind{}, shape);
}

Eigen::AlignedBox3d bounding_box(const Shape& shape) {
  struct Bounds {
    Eigen::AlignedBox3d operator()(const Cylinder& c) const {
      // Per world axis: half the axis projection plus the disc's extent r*sqrt(1 - a_i^2).
      const Eigen::Vector3d a = c.axis.normalized();
      Eigen::Vector3d half;
      for (int i = 0; i < 3; ++i)
        half[i] = 0.5 * c.height_m * std::abs(a[i]) +
                  c.radius_m * std::sqrt(std::max(0.0, 1 - a[i] * a[i]));
      return {c.center - half, c.center + half};
    }
    Eigen::AlignedBox3d operator()(const Box& b) const {
      const Eigen::Vector3d half =
          b.orientation.normalized().toRotationMatrix().cwiseAbs() * (0.5 * b.size_m);
      return {b.center - half, b.center + half};
    }
    Eigen::AlignedBox3d operator()(const Sphere& s) const {
      const Eigen::Vector3d r = Eigen::Vector3d::Constant(s.radius_m);
      return {s.center - r, s.center + r};
    }
    Eigen::AlignedBox3d operator()(const Capsule& c) const {
      const Eigen::Vector3d r = Eigen::Vector3d::Constant(c.radius_m);
      return {c.a.cwiseMin(c.b) - r, c.a.cwiseMax(c.b) + r};
    }
    Eigen::AlignedBox3d operator()(const TriangleMesh& m) const {
      Eigen::AlignedBox3d box;
      for (const auto& v : m.vertices) box.extend(v);
      return box;
    }
  };
  return std::visit(Bounds{}, shape);
}

double distance_to_shape(const Shape& shape, const Eigen::Vector3d& p) {
  struct Distance {
    const Eigen::Vector3d& p;
    double operator()(const Cylinder& c) const {
      const Eigen::Vector3d a = c.axis.normalized();
      const Eigen::Vector3d d = p - c.center;
      const double along = d.dot(a);
      const double radial = (d - along * a).norm();
      const double dr = radial - c.radius_m;
      const double dh = std::abs(along) - 0.5 * c.height_m;
      if (dr <= 0 && dh <= 0) return std::max(dr, dh);
      return std::hypot(std::max(dr, 0.0), std::max(dh, 0.0));
    }
    double operator()(const Box& b) const {
      const Eigen::Vector3d q = b.orientation.normalized().conjugate() * (p - b.center);
      const Eigen::Vector3d d = q.cwiseAbs() - 0.5 * b.size_m;
      if ((d.array() <= 0).all()) return d.maxCoeff();
      return d.cwiseMax(0.0).norm();
    }
    double operator()(const Sphere& s) const { return (p - s.center).norm() - s.radius_m; }
    double operator()(const Capsule& c) const {
      return (p - closest_on_segment(c.a, c.b, p)).norm() - c.radius_m;
    }
    double operator()(const TriangleMesh& m) const {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& t : m.triangles) {
        const Eigen::Vector3d q =
            closest_on_triangle(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
        best = std::min(best, (p - q).squaredNorm());
      }
      return std::sqrt(best);
    }
  };
  return std::visit(Distance{p}, shape);
}

}  // namespace kestrel::models
