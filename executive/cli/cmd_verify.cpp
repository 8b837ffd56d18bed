// kestrel verify: collision verification of a logged run (docs/verify.md).
//
//   kestrel verify RUN_DIR                      (RUN_DIR/trajectory.csv + RUN_DIR/scene.yaml)
//   kestrel verify TRAJECTORY --scene SCENE [--radius R] [--format auto|kestrel|tum|euroc|ulog]
//                  [--topic NAME] [--frame enu|ned] [--transform T] [--t-start S] [--t-end S]
//                  [--max-speed V] [--json]
//   kestrel verify FLIGHT.bag --topic T --scene SCENE [...]   (a ROS bag; built with ROS 1)
//
// Exit 0 clean, 1 contact, 2 bad input (the message names file, line and reason).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"
#include "executive/base/json.hpp"
#include "executive/base/time_format.hpp"
#include "executive/cli/commands.hpp"
#include "executive/flight/pictures.hpp"
#include "models/collision/collision_world.hpp"
#include "models/collision/path_verification.hpp"
#include "models/collision/track_placement.hpp"
#include "models/scene/scene.hpp"
#include "models/trajectory/plausibility.hpp"
#include "models/trajectory/trajectory.hpp"
#include "models/trajectory/trajectory_align.hpp"
#ifdef KESTREL_HAVE_ROSBAG
#include "models/rosbag_trajectory/rosbag_trajectory.hpp"
#endif

namespace kestrel::cli {
namespace {

namespace km = kestrel::models;

struct VerifyOptions {
  std::string input;
  std::string scene;
  double radius_m = 0.1;
  std::string format = "auto";
  std::string topic;           // ULog position topic, or a ROS bag's pose topic
  double max_speed_mps = 0.0;  // 0: models/params/trajectory_plausibility.yaml
  std::string frame = "enu";   // the trajectory file's frame
  std::string transform;       // "x,y,z,yaw_deg" or "x,y,z,qw,qx,qy,qz"
  std::optional<double> t_start_s, t_end_s;
  bool json = false;
  int closest = 5;
  std::string plot;  // --plot FILE.png
};

km::Scene load_scene_file(const std::string& path) {
#ifdef KESTREL_HAVE_SCENE_LOADER
  return km::load_scene(path, km::SceneUse::kVerify);  // start and goal may be left out
#else
  throw ConfigError(path + ": this kestrel was built without the scene loader (models/scene)");
#endif
}

// What a user reads to find the obstacle in the scene file.
std::string obstacle_label(const km::CollisionWorld& world, const km::Scene& scene, int body) {
  if (body < 0) return "-";
  const int index = world.body_scene_index(body);
  if (index == km::kGroundSceneIndex) return "ground";
  std::string s = "obstacle " + std::to_string(index) + " (" + world.body_kind(body);
  if (world.body_source_line(body) > 0)
    s += ", line " + std::to_string(world.body_source_line(body));
  if (!scene.obstacles[index].name.empty()) s += ", " + scene.obstacles[index].name;
  return s + ")";
}

// Relative and file-clock time, as `kestrel run` shows its contact (time_format.hpp).
std::string shown_time(const km::PathPoint& p) { return event_time(p.t_rel_ns, p.t_ns); }

std::string shown_number(double v) {  // "inf", "nan" as given, for messages
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string json_number(double v, const char* format = "%.9g") {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string json_vec(const Eigen::Vector3d& v) {
  return "[" + json_number(v.x()) + ", " + json_number(v.y()) + ", " + json_number(v.z()) + "]";
}

std::string json_point(const km::PathPoint& p) {
  return "{\"t_s\": " + json_number(p.t_s, "%.6f") +
         ", \"t_rel_s\": " + json_number(p.t_rel_s, "%.9f") +
         ", \"sample\": " + std::to_string(p.sample) +
         ", \"position_m\": " + json_vec(p.position_m) + "}";
}

std::string json_obstacle(const km::CollisionWorld& world, const km::Scene& scene, int body) {
  if (body < 0) return "null";
  const int index = world.body_scene_index(body);
  std::string s = "{\"index\": " +
                  (index == km::kGroundSceneIndex ? std::string("null") : std::to_string(index)) +
                  ", \"kind\": " + json::quote(world.body_kind(body));
  if (index != km::kGroundSceneIndex) {
    s += ", \"line\": " + std::to_string(world.body_source_line(body));
    if (!scene.obstacles[index].name.empty())
      s += ", \"name\": " + json::quote(scene.obstacles[index].name);
  }
  return s + "}";
}

void print_json(const VerifyOptions& o, const std::string& trajectory_path,
                const std::string& scene_path, const km::Trajectory& t, const km::Scene& scene,
                const km::CollisionWorld& world, const km::PathVerification& r) {
  std::string s = "{\n";
  s += "  \"result\": " + json::quote(r.clean() ? "clean" : "contact") + ",\n";
  s += "  \"exit_code\": " + std::to_string(r.clean() ? 0 : 1) + ",\n";
  s += "  \"trajectory\": {\"path\": " + json::quote(trajectory_path) +
       ", \"format\": " + json::quote(km::trajectory_format_name(t.format)) +
       ", \"samples\": " + std::to_string(r.samples) +
       ", \"duration_s\": " + json_number(r.duration_s) +
       ", \"path_length_m\": " + json_number(r.path_length_m) + ", \"notes\": [";
  for (std::size_t i = 0; i < t.notes.size(); ++i) s += (i ? ", " : "") + json::quote(t.notes[i]);
  s += "]},\n";
  s += "  \"scene\": {\"path\": " + json::quote(scene_path) +
       ", \"obstacles\": " + std::to_string(world.obstacle_count()) +
       ", \"ground_plane\": " + (world.has_ground() ? "true" : "false") + "},\n";
  s += "  \"radius_m\": " + json_number(o.radius_m) + ",\n";
  s += "  \"min_clearance_m\": " +
       (r.has_minimum ? json_number(r.minimum.distance_m) : std::string("null")) + ",\n";
  if (r.has_minimum)
    s += "  \"minimum\": {\"clearance_m\": " + json_number(r.minimum.distance_m) +
         ", \"obstacle\": " + json_obstacle(world, scene, r.minimum.body) +
         ", \"at\": " + json_point(r.minimum.where) + "},\n";
  else
    s += "  \"minimum\": null,\n";
  auto interval = [&](const km::ContactInterval& c) {
    return "{\"begin\": " + json_point(c.begin) + ", \"end\": " + json_point(c.end) +
           ", \"obstacle\": " + json_obstacle(world, scene, c.first_body) +
           ", \"deepest_m\": " + json_number(c.deepest_m) +
           ", \"deepest_obstacle\": " + json_obstacle(world, scene, c.deepest_body) +
           ", \"obstacles_touched\": " + std::to_string(c.body_count) + "}";
  };
  s += "  \"first_contact\": " +
       (r.contacts.empty() ? std::string("null") : interval(r.contacts.front())) + ",\n";
  s += "  \"contacts\": [";
  for (std::size_t i = 0; i < r.contacts.size(); ++i)
    s += std::string(i ? "," : "") + "\n    " + interval(r.contacts[i]);
  s += r.contacts.empty() ? "],\n" : "\n  ],\n";
  s += "  \"closest\": [";
  for (std::size_t i = 0; i < r.closest.size(); ++i) {
    const auto& a = r.closest[i];
    s += std::string(i ? "," : "") + "\n    {\"obstacle\": " + json_obstacle(world, scene, a.body) +
         ", \"clearance_m\": " + json_number(a.distance_m) + ", \"at\": " + json_point(a.where) +
         "}";
  }
  s += r.closest.empty() ? "],\n" : "\n  ],\n";
  s += "  \"fcl_queries\": " + std::to_string(r.fcl_queries) + "\n}\n";
  std::fputs(s.c_str(), stdout);
}

void print_table(const VerifyOptions& o, const std::string& trajectory_path,
                 const std::string& scene_path, const km::Trajectory& t, const km::Scene& scene,
                 const km::CollisionWorld& world, const km::PathVerification& r) {
  std::printf("kestrel verify: %s\n", r.clean() ? "CLEAN - no contact" : "CONTACT");
  std::printf("  trajectory  %s (%s, %lld samples, %.3f s, %.2f m)\n", trajectory_path.c_str(),
              km::trajectory_format_name(t.format), static_cast<long long>(r.samples), r.duration_s,
              r.path_length_m);
  for (const auto& note : t.notes) std::printf("              note: %s\n", note.c_str());
  std::printf("  scene       %s (%d obstacle%s%s)\n", scene_path.c_str(), world.obstacle_count(),
              world.obstacle_count() == 1 ? "" : "s", world.has_ground() ? " + ground plane" : "");
  std::printf("  vehicle     sphere of radius %.3f m, swept linearly between samples\n",
              o.radius_m);
  if (r.has_minimum) {
    const auto& m = r.minimum;
    std::printf("  min clearance  %+.4f m at %s, (%.3f, %.3f, %.3f), %s\n", m.distance_m,
                shown_time(m.where).c_str(), m.where.position_m.x(), m.where.position_m.y(),
                m.where.position_m.z(), obstacle_label(world, scene, m.body).c_str());
  } else {
    std::printf("  min clearance  none (the scene has no obstacles and no ground)\n");
  }
  if (!r.contacts.empty()) {
    const auto& c = r.contacts.front();
    std::printf("  first contact  %s, (%.3f, %.3f, %.3f), %s\n", shown_time(c.begin).c_str(),
                c.begin.position_m.x(), c.begin.position_m.y(), c.begin.position_m.z(),
                obstacle_label(world, scene, c.first_body).c_str());
    std::printf("\ncontact intervals (%zu):\n", r.contacts.size());
    std::printf("  %4s  %11s  %11s  %9s  %10s  %s\n", "#", "begin [s]", "end [s]", "for [s]",
                "deepest [m]", "obstacle");
    for (std::size_t i = 0; i < r.contacts.size(); ++i) {
      const auto& k = r.contacts[i];
      std::printf(
          "  %4zu  %11s  %11s  %9s  %+10.4f  %s%s\n", i + 1,
          shown_seconds(k.begin.t_rel_ns).c_str(), shown_seconds(k.end.t_rel_ns).c_str(),
          shown_seconds(k.end.t_rel_ns - k.begin.t_rel_ns).c_str(), k.deepest_m,
          obstacle_label(world, scene, k.first_body).c_str(),
          k.body_count > 1 ? (" and " + std::to_string(k.body_count - 1) + " more").c_str() : "");
    }
  }
  if (!r.closest.empty()) {
    std::printf("\nclosest approach (nearest %zu):\n", r.closest.size());
    std::printf("  %13s  %10s  %26s  %s\n", "clearance [m]", "t [s]", "position [m]", "obstacle");
    for (const auto& a : r.closest)
      std::printf("  %+13.4f  %10s  (%7.3f, %7.3f, %7.3f)  %s\n", a.distance_m,
                  shown_seconds(a.where.t_rel_ns).c_str(), a.where.position_m.x(),
                  a.where.position_m.y(), a.where.position_m.z(),
                  obstacle_label(world, scene, a.body).c_str());
  }
  std::printf("\nexit %d (%s)\n", r.clean() ? 0 : 1, r.clean() ? "clean" : "contact");
}

bool is_bag(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".bag") == 0;
}

// A trajectory file, or a ROS bag's pose topic (models/rosbag_trajectory, built with ROS 1).
km::Trajectory load_any_trajectory(const std::string& path, const VerifyOptions& o,
                                   km::TrajectoryFormat format, bool run_folder) {
  if (!is_bag(path)) {
    return km::load_trajectory(path, format, km::TrajectoryReadOptions{o.topic, run_folder});
  }
  if (o.topic.empty())
    throw ConfigError("verify: " + path + " is a ROS bag: give the pose topic with --topic T");
#ifdef KESTREL_HAVE_ROSBAG
  return km::load_rosbag_trajectory(path, o.topic);
#else
  throw ConfigError(path + ": this kestrel was built without ROS 1 (docs/ros.md): no bag reader");
#endif
}

int run_verify(const VerifyOptions& o) {
  namespace fs = std::filesystem;
  const km::TrajectoryFormat format = km::trajectory_format_from_name(o.format);
  if (!(o.radius_m >= 0.0 && o.radius_m <= kMaxLengthM))
    throw ConfigError("verify: --radius must be a finite number in [0, 1e6] m (got " +
                      shown_number(o.radius_m) + ")");
  if (o.closest < 1 || o.closest > km::kMaxClosest)
    throw ConfigError("verify: --closest must be in [1, " + std::to_string(km::kMaxClosest) +
                      "] (got " + std::to_string(o.closest) + ")");
  std::string trajectory_path = o.input;
  std::string scene_path = o.scene;
  std::error_code ec;
  if (fs::is_directory(o.input, ec)) {
    trajectory_path = (fs::path(o.input) / "trajectory.csv").string();
    if (scene_path.empty()) scene_path = (fs::path(o.input) / "scene.yaml").string();
  } else if (!fs::exists(o.input, ec)) {
    throw ConfigError(o.input + ": no such run folder or trajectory file");
  } else if (scene_path.empty()) {
    throw ConfigError("verify: " + o.input +
                      " is a trajectory file: give the scene with --scene SCENE");
  }
  km::TrajectoryAlignment alignment;
  alignment.frame = km::trajectory_frame_from_name(o.frame);
  if (!o.transform.empty()) km::parse_transform(o.transform, alignment);
  alignment.t_start_s = o.t_start_s;
  alignment.t_end_s = o.t_end_s;
  km::Trajectory trajectory =
      load_any_trajectory(trajectory_path, o, format, fs::is_directory(o.input, ec));
  km::align_trajectory(trajectory, alignment);
  km::PlausibilityLimits limits = km::plausibility_limits();
  if (o.max_speed_mps != 0.0) limits.max_speed_mps = o.max_speed_mps;
  km::check_plausible_flight(trajectory, limits);
  const km::Scene scene = load_scene_file(scene_path);
  km::CollisionWorld world(scene);

  std::vector<std::int64_t> t_ns;
  std::vector<Eigen::Vector3d> positions;
  t_ns.reserve(trajectory.samples.size());
  positions.reserve(trajectory.samples.size());
  for (const auto& s : trajectory.samples) {
    t_ns.push_back(s.t_ns);
    positions.push_back(s.position_m);
  }
  km::check_track_placement(scene, world, t_ns, positions, o.radius_m, trajectory_path, scene_path);
  const km::PathVerification result =
      km::verify_path(world, t_ns, positions, o.radius_m, o.closest);
  if (!o.plot.empty())
    flight::draw_verify_plot(scene, world, t_ns, positions, result, trajectory_path, o.plot);
  if (o.json)
    print_json(o, trajectory_path, scene_path, trajectory, scene, world, result);
  else
    print_table(o, trajectory_path, scene_path, trajectory, scene, world, result);
  return result.clean() ? 0 : 1;
}

}  // namespace

Command add_verify_command(CLI::App& app) {
  auto options = std::make_shared<VerifyOptions>();
  CLI::App* sub = app.add_subcommand("verify",
                                     "Collision verification of a logged run: the vehicle sphere "
                                     "swept between samples against the scene");
  sub->add_option("input", options->input,
                  "RUN_DIR (trajectory.csv + scene.yaml) or a TRAJECTORY file")
      ->required();
  sub->add_option("--scene", options->scene, "Scene file (default RUN_DIR/scene.yaml)");
  sub->add_option("--radius", options->radius_m,
                  "Vehicle sphere radius in m (default 0.1, the paper's)");
  sub->add_option("--format", options->format,
                  "Trajectory format: auto|kestrel|tum|euroc|ulog (default auto)");
  sub->add_option("--topic", options->topic,
                  "ULog: the position topic (default vehicle_local_position, else "
                  "vehicle_odometry); ROS bag (FILE.bag): the pose topic "
                  "(geometry_msgs/PoseStamped, nav_msgs/Odometry or "
                  "geometry_msgs/TransformStamped)");
  sub->add_option("--frame", options->frame,
                  "Frame of the trajectory file: enu (default) or ned (a ULog is converted "
                  "from NED by its reader)");
  sub->add_option("--transform", options->transform,
                  "Log frame -> scene frame: 'x,y,z,yaw_deg' or 'x,y,z,qw,qx,qy,qz' "
                  "(p_scene = R p + t)");
  sub->add_option("--t-start", options->t_start_s,
                  "Verify from this time on, s since the file's first sample");
  sub->add_option("--t-end", options->t_end_s,
                  "Verify up to this time, s since the file's first sample");
  sub->add_option("--max-speed", options->max_speed_mps,
                  "Refuse a track whose consecutive samples imply a faster speed, m/s (default "
                  "100, models/params/trajectory_plausibility.yaml)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--closest", options->closest, "How many nearest obstacles to list (default 5)");
  sub->add_flag("--json", options->json, "Print the report as JSON");
  sub->add_option("--plot", options->plot,
                  "Draw FILE.png: top and side views with insets zoomed on the closest approach "
                  "and each contact, the obstacle named");
  return [options] { return run_verify(*options); };
}

}  // namespace kestrel::cli
