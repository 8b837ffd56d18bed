#include "executive/flight/mcap_export.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <variant>

#include "executive/base/error.hpp"
#include "executive/base/json.hpp"
#include "executive/flight/mcap_writer.hpp"
#include "executive/flight/run_folder.hpp"
#include "executive/runner.hpp"
#include "models/run_log/run_log.hpp"
#include "models/scene/scene.hpp"
#include "models/trajectory/trajectory.hpp"

namespace kestrel::flight {
namespace {

namespace fs = std::filesystem;
using J = json::Value;

constexpr const char* kWorld = "world";
constexpr const char* kBody = "body";
constexpr const char* kCamera = "camera";  // optical frame: x right, y down, z forward

// ---- JSON schemas (jsonschema encoding) of the Foxglove types we write -------------------

J number() { return J{{"type", "number"}}; }
J integer() { return J{{"type", "integer"}}; }
J text() { return J{{"type", "string"}}; }
J boolean() { return J{{"type", "boolean"}}; }
J object(J properties) { return J{{"type", "object"}, {"properties", std::move(properties)}}; }
J array_of(J items) { return J{{"type", "array"}, {"items", std::move(items)}}; }
J time_schema() {
  return object({{"sec", {{"type", "integer"}, {"minimum", 0}}},
                 {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}});
}
J vec3_schema() { return object({{"x", number()}, {"y", number()}, {"z", number()}}); }
J quat_schema() {
  return object({{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}});
}
J pose_schema() { return object({{"position", vec3_schema()}, {"orientation", quat_schema()}}); }
J color_schema() {
  return object({{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
}
std::string schema_text(const std::string& title, J properties) {
  J s = object(std::move(properties));
  s["title"] = title;
  return s.dump();
}

std::string frame_transform_schema() {
  return schema_text("foxglove.FrameTransform", {{"timestamp", time_schema()},
                                                 {"parent_frame_id", text()},
                                                 {"child_frame_id", text()},
                                                 {"translation", vec3_schema()},
                                                 {"rotation", quat_schema()}});
}
std::string pose_in_frame_schema() {
  return schema_text("foxglove.PoseInFrame",
                     {{"timestamp", time_schema()}, {"frame_id", text()}, {"pose", pose_schema()}});
}
std::string scene_update_schema() {
  const J shaped =
      object({{"pose", pose_schema()}, {"size", vec3_schema()}, {"color", color_schema()}});
  J cylinder = shaped;
  cylinder["properties"]["bottom_scale"] = number();
  cylinder["properties"]["top_scale"] = number();
  const J line = object({{"type", {{"type", "integer"}, {"enum", {0, 1, 2}}}},
                         {"pose", pose_schema()},
                         {"thickness", number()},
                         {"scale_invariant", boolean()},
                         {"points", array_of(vec3_schema())},
                         {"color", color_schema()},
                         {"colors", array_of(color_schema())},
                         {"indices", array_of(integer())}});
  const J triangles = object({{"pose", pose_schema()},
                              {"points", array_of(vec3_schema())},
                              {"color", color_schema()},
                              {"colors", array_of(color_schema())},
                              {"indices", array_of(integer())}});
  const J entity = object({{"timestamp", time_schema()},
                           {"frame_id", text()},
                           {"id", text()},
                           {"lifetime", time_schema()},
                           {"frame_locked", boolean()},
                           {"metadata", array_of(object({{"key", text()}, {"value", text()}}))},
                           {"arrows", array_of(object({}))},
                           {"cubes", array_of(shaped)},
                           {"spheres", array_of(shaped)},
                           {"cylinders", array_of(cylinder)},
                           {"lines", array_of(line)},
                           {"triangles", array_of(triangles)},
                           {"texts", array_of(object({}))},
                           {"models", array_of(object({}))}});
  const J deletion = object({{"timestamp", time_schema()}, {"type", integer()}, {"id", text()}});
  return schema_text("foxglove.SceneUpdate",
                     {{"deletions", array_of(deletion)}, {"entities", array_of(entity)}});
}
J base64_bytes() { return J{{"type", "string"}, {"contentEncoding", "base64"}}; }
J numeric_type() {  // foxglove.NumericType
  J one_of = J::array();
  const char* names[] = {"UNKNOWN", "UINT8", "INT8",    "UINT16", "INT16",
                         "UINT32",  "INT32", "FLOAT32", "FLOAT64"};
  for (int i = 0; i < 9; ++i) one_of.push_back(J{{"title", names[i]}, {"const", i}});
  return J{{"title", "foxglove.NumericType"}, {"oneOf", one_of}};
}
std::string point_cloud_schema() {
  return schema_text("foxglove.PointCloud",
                     {{"timestamp", time_schema()},
                      {"frame_id", text()},
                      {"pose", pose_schema()},
                      {"point_stride", {{"type", "integer"}, {"minimum", 0}}},
                      {"fields", array_of(object({{"name", text()},
                                                  {"offset", {{"type", "integer"}, {"minimum", 0}}},
                                                  {"type", numeric_type()}}))},
                      {"data", base64_bytes()}});
}
std::string raw_image_schema() {
  return schema_text("foxglove.RawImage", {{"timestamp", time_schema()},
                                           {"frame_id", text()},
                                           {"width", {{"type", "integer"}, {"minimum", 0}}},
                                           {"height", {{"type", "integer"}, {"minimum", 0}}},
                                           {"encoding", text()},
                                           {"step", {{"type", "integer"}, {"minimum", 0}}},
                                           {"data", base64_bytes()}});
}
std::string command_schema() {
  return schema_text("kestrel.Command", {{"timestamp", time_schema()},
                                         {"accel_mps2", vec3_schema()},
                                         {"yaw_rad", number()},
                                         {"source", text()},
                                         {"iterations", integer()},
                                         {"rounds", integer()},
                                         {"solve_ms", number()},
                                         {"predicted_clearance_m", number()},
                                         {"fallback", text()},
                                         {"solver_status", integer()}});
}

// ---- message values ----------------------------------------------------------------------

J time_of(std::int64_t t_ns) {
  return J{{"sec", t_ns / 1'000'000'000}, {"nsec", t_ns % 1'000'000'000}};
}
J vec3(const Eigen::Vector3d& v) { return J{{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
J quat(const Eigen::Quaterniond& q) {
  return J{{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}
J pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return J{{"position", vec3(p)}, {"orientation", quat(q)}};
}
J color(double r, double g, double b, double a) {
  return J{{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
J entity(const std::string& id, std::int64_t t_ns) {
  J e;
  e["timestamp"] = time_of(t_ns);
  e["frame_id"] = kWorld;
  e["id"] = id;
  e["lifetime"] = time_of(0);  // forever (until replaced by the same id)
  e["frame_locked"] = false;
  e["metadata"] = J::array();
  for (const char* list :
       {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"})
    e[list] = J::array();
  return e;
}
J line_strip(const std::vector<Eigen::Vector3d>& points, double thickness_m, J rgba) {
  J l;
  l["type"] = 0;  // LINE_STRIP
  l["pose"] = pose(Eigen::Vector3d::Zero());
  l["thickness"] = thickness_m;
  l["scale_invariant"] = false;
  l["points"] = J::array();
  for (const auto& p : points) l["points"].push_back(vec3(p));
  l["color"] = std::move(rgba);
  l["colors"] = J::array();
  l["indices"] = J::array();
  return l;
}
// RFC 4648 base64 (with padding): how JSON carries Foxglove's `bytes` fields.
std::string base64(const unsigned char* data, std::size_t n) {
  static const char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t b0 = data[i], b1 = i + 1 < n ? data[i + 1] : 0,
                        b2 = i + 2 < n ? data[i + 2] : 0;
    const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += i + 1 < n ? kDigits[(v >> 6) & 63] : '=';
    out += i + 2 < n ? kDigits[v & 63] : '=';
  }
  return out;
}

// A foxglove.PointCloud of float32 x y z in the world (the bytes points.bin holds).
J point_cloud(std::int64_t t_ns, const std::vector<Eigen::Vector3f>& points) {
  static_assert(sizeof(Eigen::Vector3f) == 12, "packed float32 x y z");
  J fields = J::array();
  const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
    fields.push_back(J{{"name", axes[i]}, {"offset", 4 * i}, {"type", 7}});
  return J{{"timestamp", time_of(t_ns)},
           {"frame_id", kWorld},
           {"pose", pose(Eigen::Vector3d::Zero())},
           {"point_stride", 12},
           {"fields", std::move(fields)},
           {"data", base64(reinterpret_cast<const unsigned char*>(points.data()),
                           points.size() * sizeof(Eigen::Vector3f))}};
}

std::string dump(const J& j) { return j.dump(-1, ' ', false, J::error_handler_t::replace); }

// Foxglove's cylinder stands on its local z axis: the rotation taking z to `axis`.
Eigen::Quaterniond z_to(const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized());
}
J cylinder(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double radius_m,
           double height_m, const J& rgba) {
  return J{{"pose", pose(center, z_to(axis))},
           {"size", vec3({2 * radius_m, 2 * radius_m, height_m})},
           {"bottom_scale", 1.0},
           {"top_scale", 1.0},
           {"color", rgba}};
}
J sphere(const Eigen::Vector3d& center, double radius_m, const J& rgba) {
  return J{{"pose", pose(center)},
           {"size", vec3(Eigen::Vector3d::Constant(2 * radius_m))},
           {"color", rgba}};
}

// Obstacles, ground, start and goal, the flown path: one SceneUpdate.
std::string scene_message(const models::Scene& scene, const models::Trajectory& flown,
                          std::int64_t t_ns) {
  const J obstacle_color = color(0.45, 0.33, 0.22, 0.9);
  J obstacles = entity("obstacles", t_ns);
  for (const auto& o : scene.obstacles) {
    std::visit(
        [&](const auto& s) {
          using T = std::decay_t<decltype(s)>;
          if constexpr (std::is_same_v<T, models::Cylinder>) {
            obstacles["cylinders"].push_back(
                cylinder(s.center, s.axis, s.radius_m, s.height_m, obstacle_color));
          } else if constexpr (std::is_same_v<T, models::Box>) {
            obstacles["cubes"].push_back(J{{"pose", pose(s.center, s.orientation.normalized())},
                                           {"size", vec3(s.size_m)},
                                           {"color", obstacle_color}});
          } else if constexpr (std::is_same_v<T, models::Sphere>) {
            obstacles["spheres"].push_back(sphere(s.center, s.radius_m, obstacle_color));
          } else if constexpr (std::is_same_v<T, models::Capsule>) {
            const Eigen::Vector3d ab = s.b - s.a;
            if (ab.norm() > 0)
              obstacles["cylinders"].push_back(
                  cylinder(0.5 * (s.a + s.b), ab, s.radius_m, ab.norm(), obstacle_color));
            obstacles["spheres"].push_back(sphere(s.a, s.radius_m, obstacle_color));
            obstacles["spheres"].push_back(sphere(s.b, s.radius_m, obstacle_color));
          } else {  // TriangleMesh, already placed in the world
            J t{{"pose", pose(Eigen::Vector3d::Zero())},
                {"points", J::array()},
                {"color", obstacle_color},
                {"colors", J::array()},
                {"indices", J::array()}};
            for (const auto& tri : s.triangles)
              for (int k = 0; k < 3; ++k)
                t["points"].push_back(vec3(s.vertices[static_cast<std::size_t>(tri[k])]));
            obstacles["triangles"].push_back(std::move(t));
          }
        },
        o.shape);
  }
  J update{{"deletions", J::array()}, {"entities", J::array()}};
  update["entities"].push_back(std::move(obstacles));
  if (scene.ground_plane) {
    // A thin slab over the scene's bounds, its top face at the ground.
    J ground = entity("ground", t_ns);
    const Eigen::Vector3d lo = scene.bounds.min(), hi = scene.bounds.max();
    const double thickness_m = 0.02;
    ground["cubes"].push_back(J{{"pose", pose({0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()),
                                               scene.ground_z_m - 0.5 * thickness_m})},
                                {"size", vec3({hi.x() - lo.x(), hi.y() - lo.y(), thickness_m})},
                                {"color", color(0.5, 0.5, 0.5, 0.35)}});
    update["entities"].push_back(std::move(ground));
  }
  J marks = entity("start_goal", t_ns);
  if (scene.has_start)
    marks["spheres"].push_back(sphere(scene.start, 0.3, color(0.1, 0.8, 0.2, 1)));
  if (scene.has_goal) marks["spheres"].push_back(sphere(scene.goal, 0.3, color(0.9, 0.1, 0.1, 1)));
  update["entities"].push_back(std::move(marks));
  std::vector<Eigen::Vector3d> path;
  path.reserve(flown.samples.size());
  for (const auto& s : flown.samples) path.push_back(s.position_m);
  J track = entity("flown_path", t_ns);
  track["lines"].push_back(line_strip(path, 0.04, color(0.1, 0.4, 0.9, 0.8)));
  update["entities"].push_back(std::move(track));
  return dump(update);
}

struct Pending {
  std::int64_t t_ns;
  int stream;  // ties keep the streams in a fixed order
  std::uint16_t channel;
  std::string data;
};

std::int64_t checked_ns(double t_s, const std::string& file) {
  if (!(t_s >= 0 && t_s < 1e9))
    throw ConfigError(file + ": time " + std::to_string(t_s) +
                      " s cannot be an MCAP log time (must be >= 0 and < 1e9 s)");
  return from_seconds(t_s);
}

}  // namespace

McapExport export_run_mcap(const std::string& run_dir, const McapExportOptions& options) {
  const fs::path dir(run_dir);
  const std::string trajectory_path = (dir / "trajectory.csv").string();
  const std::string scene_path = (dir / "scene.yaml").string();
  const std::string commands_path = (dir / "commands.csv").string();
  const std::string horizons_path = (dir / "horizons.csv").string();
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw ConfigError(run_dir + ": not a run folder (the MCAP export reads a run folder)");
  if (!fs::exists(trajectory_path, ec))
    throw ConfigError(trajectory_path +
                      ": no such file (the MCAP export needs the run's trajectory)");
  models::Trajectory trajectory =
      models::load_trajectory(trajectory_path, models::TrajectoryFormat::kKestrel,
                              models::TrajectoryReadOptions{"", /*run_folder_file=*/true});
  McapExport out;
  for (const auto& note : trajectory.notes) out.notes.push_back(trajectory_path + ": " + note);
  // MCAP log times are unsigned. A replay's clock starts at its first depth frame, so the
  // poses recorded before it have negative times: left out, and said.
  const auto negative = std::find_if(trajectory.samples.begin(), trajectory.samples.end(),
                                     [](const auto& s) { return s.t_ns >= 0; });
  if (negative != trajectory.samples.begin()) {
    const auto n = negative - trajectory.samples.begin();
    out.notes.push_back(trajectory_path + ": " + std::to_string(n) +
                        " row(s) before t = 0 (a replay's poses before its first depth frame) "
                        "left out: MCAP log times cannot be negative");
    trajectory.samples.erase(trajectory.samples.begin(), negative);
  }
  if (trajectory.samples.empty())
    throw ConfigError(trajectory_path + ": no row at t >= 0 (MCAP log times cannot be negative)");

  McapWriter writer("",
                    std::string("kestrel ") + kestrel_version() + " (kestrel export --format mcap)",
                    options.chunk_bytes);
  std::map<std::string, std::uint16_t> schemas;  // one schema record per type
  const auto channel = [&](const std::string& schema, const std::string& schema_json,
                           const std::string& topic) {
    if (!schemas.count(schema))
      schemas[schema] = writer.add_schema(schema, "jsonschema", schema_json);
    const std::uint16_t id = writer.add_channel(schemas[schema], topic, "json");
    out.topics.push_back({topic, schema, 0});
    return id;
  };
  std::vector<Pending> pending;
  std::int64_t t_first = trajectory.samples.empty() ? 0 : trajectory.samples.front().t_ns;

  if (fs::exists(scene_path, ec)) {
    const models::Scene scene = models::load_scene(scene_path, models::SceneUse::kVerify);
    const std::uint16_t id = channel("foxglove.SceneUpdate", scene_update_schema(), "/scene");
    pending.push_back({-1, 0, id, scene_message(scene, trajectory, 0)});  // time set below
  } else {
    out.notes.push_back(scene_path + ": no scene in the run folder; /scene left out");
  }

  const std::uint16_t tf = channel("foxglove.FrameTransform", frame_transform_schema(), "/tf");
  const std::uint16_t pose_channel =
      channel("foxglove.PoseInFrame", pose_in_frame_schema(), "/vehicle/pose");
  for (const auto& s : trajectory.samples) {
    const Eigen::Quaterniond q = s.orientation.normalized();
    J t{{"timestamp", time_of(s.t_ns)},
        {"parent_frame_id", kWorld},
        {"child_frame_id", kBody},
        {"translation", vec3(s.position_m)},
        {"rotation", quat(q)}};
    pending.push_back({s.t_ns, 1, tf, dump(t)});
    J p{{"timestamp", time_of(s.t_ns)}, {"frame_id", kWorld}, {"pose", pose(s.position_m, q)}};
    pending.push_back({s.t_ns, 2, pose_channel, dump(p)});
  }

  if (fs::exists(horizons_path, ec)) {
    const std::uint16_t id = channel("foxglove.SceneUpdate", scene_update_schema(), "/horizons");
    for (const auto& h : read_horizons_csv(horizons_path, &out.notes)) {
      const std::int64_t t = checked_ns(h.t_s, horizons_path);
      J e = entity("horizon", t);
      e["lines"].push_back(line_strip(h.position_m, 0.03, color(1.0, 0.55, 0.0, 0.9)));
      J update{{"deletions", J::array()}, {"entities", J::array({e})}};
      pending.push_back({t, 3, id, dump(update)});
    }
  } else {
    out.notes.push_back(horizons_path + ": no horizons in the run folder; /horizons left out");
  }

  if (fs::exists(commands_path, ec)) {
    const std::uint16_t id = channel("kestrel.Command", command_schema(), "/commands");
    for (const auto& c : read_commands_csv(commands_path, &out.notes)) {
      const std::int64_t t = checked_ns(c.t_s, commands_path);
      J m{{"timestamp", time_of(t)},
          {"accel_mps2", vec3(c.accel_mps2)},
          {"yaw_rad", c.yaw_rad},
          {"source", c.source}};
      if (c.has_status) {
        m["iterations"] = c.iterations;
        m["rounds"] = c.rounds;
        m["solve_ms"] = c.solve_ms;
        m["predicted_clearance_m"] = c.predicted_clearance_m;
        m["fallback"] = c.fallback;
        m["solver_status"] = c.solver_status;
      }
      pending.push_back({t, 4, id, dump(m)});
    }
  } else {
    out.notes.push_back(commands_path + ": no commands in the run folder; /commands left out");
  }

  const std::string points_path = (dir / "points.bin").string();
  if (fs::exists(points_path, ec)) {
    const std::uint16_t obstacles =
        channel("foxglove.PointCloud", point_cloud_schema(), "/points/obstacles");
    const std::uint16_t edges =
        channel("foxglove.PointCloud", point_cloud_schema(), "/points/edges");
    auto frames = models::read_point_frames(points_path);
    for (auto& note : frames.notes) out.notes.push_back(std::move(note));
    for (const auto& f : frames.records) {
      if (f.header.capture_ns < 0) throw ConfigError(points_path + ": a negative capture time");
      pending.push_back({f.header.capture_ns, 5, obstacles,
                         dump(point_cloud(f.header.capture_ns, f.obstacle_points))});
      pending.push_back(
          {f.header.capture_ns, 6, edges, dump(point_cloud(f.header.capture_ns, f.edge_points))});
    }
  } else {
    out.notes.push_back(points_path +
                        ": no per-frame obstacle or edge points in the run folder (logger "
                        "points_every_n 0, or no perception); /points/* left out");
  }

  const std::string depth_path = (dir / "depth.bin").string();
  const bool has_depth = fs::exists(depth_path, ec);
  if (options.depth_images && has_depth) {
    const std::uint16_t images = channel("foxglove.RawImage", raw_image_schema(), "/depth");
    auto frames = models::read_depth_frames(depth_path);
    for (auto& note : frames.notes) out.notes.push_back(std::move(note));
    for (const auto& f : frames.records) {
      const auto& h = f.header;
      if (h.capture_ns < 0) throw ConfigError(depth_path + ": a negative capture time");
      J image{{"timestamp", time_of(h.capture_ns)},
              {"frame_id", kCamera},
              {"width", h.width_px},
              {"height", h.height_px},
              {"encoding", "16UC1"},  // little-endian millimetres, 0 = no return
              {"step", 2 * h.width_px},
              {"data", base64(reinterpret_cast<const unsigned char*>(f.depth_mm.data()),
                              f.depth_mm.size() * sizeof(std::uint16_t))}};
      pending.push_back({h.capture_ns, 7, images, dump(image)});
      // Where the image was taken: world -> camera at its capture (Foxglove places it).
      J t{{"timestamp", time_of(h.capture_ns)},
          {"parent_frame_id", kWorld},
          {"child_frame_id", kCamera},
          {"translation", vec3(h.camera_position_m)},
          {"rotation", quat(h.world_from_camera.normalized())}};
      pending.push_back({h.capture_ns, 1, tf, dump(t)});
    }
  } else if (options.depth_images) {
    out.notes.push_back(depth_path +
                        ": depth images asked for, but the run recorded none (record them with "
                        "--set logger.depth_every_n=N); /depth left out");
  } else if (has_depth) {
    out.notes.push_back(depth_path +
                        ": the run recorded depth images; --depth-images exports them");
  }

  // The scene is shown from the first instant of any stream on.
  for (const auto& p : pending)
    if (p.t_ns >= 0) t_first = std::min(t_first, p.t_ns);
  for (auto& p : pending)
    if (p.t_ns < 0) {
      p.t_ns = t_first;
      J scene = J::parse(p.data);
      for (auto& e : scene["entities"]) e["timestamp"] = time_of(t_first);
      p.data = dump(scene);
    }
  std::stable_sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) {
    return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.stream < b.stream;
  });
  for (const auto& p : pending) {
    writer.add_message(p.channel, static_cast<std::uint64_t>(p.t_ns), p.data);
    ++out.topics[p.channel - 1].messages;  // one channel per topic, in order
  }
  out.messages = writer.message_count();
  out.bytes = writer.finish();
  out.chunks = writer.chunk_count();
  return out;
}

}  // namespace kestrel::flight
