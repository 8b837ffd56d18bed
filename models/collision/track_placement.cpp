#include "models/collision/track_placement.hpp"

#include <algorithm>
#include <cstdio>

#include "executive/base/error.hpp"
#include "executive/base/time_format.hpp"

namespace kestrel::models {
namespace {

std::string num(double v, const char* format = "%.3f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}
std::string vec(const Eigen::Vector3d& v, const char* format = "%g") {
  return "(" + num(v.x(), format) + ", " + num(v.y(), format) + ", " + num(v.z(), format) + ")";
}

const char* kFrameHint =
    "is the log in another frame than the scene: NED (--frame ned) or offset or rotated "
    "(--transform x,y,z,yaw_deg)?";

std::string obstacle_name(const Scene& scene, const CollisionWorld& world, int body) {
  const int index = world.body_scene_index(body);
  std::string s = "obstacle " + std::to_string(index) + " (" + world.body_kind(body);
  if (world.body_source_line(body) > 0)
    s += ", line " + std::to_string(world.body_source_line(body));
  if (!scene.obstacles[static_cast<std::size_t>(index)].name.empty())
    s += ", " + scene.obstacles[static_cast<std::size_t>(index)].name;
  return s + ")";
}

}  // namespace

void check_track_placement(const Scene& scene, CollisionWorld& world,
                           const std::vector<std::int64_t>& t_ns,
                           const std::vector<Eigen::Vector3d>& positions_m, double radius_m,
                           const std::string& track, const std::string& scene_path) {
  if (positions_m.empty() || t_ns.size() != positions_m.size()) return;
  Eigen::AlignedBox3d span;
  bool any_inside = false;
  for (const auto& p : positions_m) {
    span.extend(p);
    any_inside = any_inside || scene.bounds.contains(p);
  }
  if (!any_inside)
    throw ConfigError(track + ": the track lies wholly outside the scene's bounds (" + scene_path +
                      ": min " + vec(scene.bounds.min()) + ", max " + vec(scene.bounds.max()) +
                      " m): its " + std::to_string(positions_m.size()) + " samples span " +
                      vec(span.min()) + " to " + vec(span.max()) + " m; " + kFrameHint);

  const Eigen::Vector3d& first = positions_m.front();
  const std::string when =
      "the first sample (" + event_time(0, t_ns.front()) + ", at " + vec(first, "%.3f") + " m)";
  if (world.has_ground()) {
    const double below_m = scene.ground_z_m - first.z();
    if (below_m > radius_m)
      throw ConfigError(track + ": " + when + " is " + num(below_m) +
                        " m below the ground plane z = " + num(scene.ground_z_m, "%g") + " of " +
                        scene_path + ": the track starts underground; " + kFrameHint +
                        " (a scene without ground: ground_plane: false)");
  }
  // The probe is the vehicle sphere (at least 1 mm: FCL degenerates on smaller ones); its
  // signed distance d is the centre's depth below the surface minus the probe radius.
  const double probe_m = std::max(radius_m, 1e-3);
  for (int body = 0; body < world.obstacle_count(); ++body) {
    if (!world.body_box(body).contains(first)) continue;  // cannot be inside
    const double depth_m =
        -(world.swept_distance(body, first, first, probe_m).distance_m + probe_m);
    if (depth_m > radius_m)
      throw ConfigError(track + ": " + when + " is " + num(depth_m) + " m inside " +
                        obstacle_name(scene, world, body) + " of " + scene_path +
                        ": the track starts inside an obstacle; " + kFrameHint);
  }
}

}  // namespace kestrel::models
