#include "executive/flight/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "executive/base/input_limits.hpp"
#include "executive/base/json.hpp"

namespace kestrel::flight {
namespace {

// A numeric report field, when the plugin reported it.
std::optional<double> report_number(const RunResult& run, const std::string& task,
                                    const std::string& key) {
  const std::string* text = run.report_field(task, key);
  if (text == nullptr || *text == "null") return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text->c_str(), &end);
  if (end == text->c_str()) return std::nullopt;
  return v;
}

std::optional<Eigen::Vector3d> report_vec3(const RunResult& run, const std::string& task,
                                           const std::string& key) {
  const std::string* text = run.report_field(task, key);
  if (text == nullptr) return std::nullopt;
  Eigen::Vector3d v;
  if (std::sscanf(text->c_str(), " [ %lf , %lf , %lf ]", &v.x(), &v.y(), &v.z()) != 3)
    return std::nullopt;
  return v;
}

// The task running `plugin` (the schedule names tasks freely).
std::string task_of(const RunResult& run, const std::string& plugin) {
  for (const auto& t : run.schedule.tasks)
    if (t.plugin == plugin) return t.name;
  return "";
}

// A state a path can be measured on: finite and within the coordinate limit. A diverged
// run's states past that (1e20 m, NaN) would make every distance and speed absurd.
bool measurable(const TrajectorySample& s) {
  return s.position_m.allFinite() && s.velocity_mps.allFinite() &&
         s.position_m.cwiseAbs().maxCoeff() <= kMaxCoordinateM &&
         s.velocity_mps.cwiseAbs().maxCoeff() <= kMaxCoordinateM;
}

}  // namespace

double min_clearance_along(const models::Scene& scene,
                           const std::vector<TrajectorySample>& trajectory, double radius_m,
                           Eigen::Vector3d* where) {
  double best = std::numeric_limits<double>::infinity();
  // Broad phase: obstacle boxes grown by the best clearance so far skip most pairs.
  std::vector<Eigen::AlignedBox3d> boxes;
  boxes.reserve(scene.obstacles.size());
  for (const auto& o : scene.obstacles) boxes.push_back(models::bounding_box(o.shape));
  for (const auto& s : trajectory) {
    for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
      if (std::isfinite(best) && boxes[i].exteriorDistance(s.position_m) - radius_m > best)
        continue;
      const double d = models::distance_to_shape(scene.obstacles[i].shape, s.position_m) - radius_m;
      if (d < best) {
        best = d;
        if (where) *where = s.position_m;
      }
    }
    if (scene.ground_plane) {
      const double d = s.position_m.z() - scene.ground_z_m - radius_m;
      if (d < best) {
        best = d;
        if (where) *where = s.position_m;
      }
    }
  }
  return best;
}

FlightSummary summarize_flight(const RunResult& run, const models::Scene& scene,
                               const std::vector<TrajectorySample>& trajectory,
                               double target_speed_mps, double vehicle_radius_m) {
  FlightSummary f;
  f.outcome = run.outcome.name == "completed" ? "timeout" : run.outcome.name;
  f.detail = run.outcome.name == "completed"
                 ? "the schedule's duration ran out before the goal was reached"
                 : run.outcome.detail;
  f.exit_code = f.outcome == "reached" ? 0 : 1;
  f.time_s = to_seconds(run.sim_time_ns);
  f.target_speed_mps = target_speed_mps;
  f.deadline_misses = run.deadline_misses;

  const std::string logger = task_of(run, "logger");
  const std::string monitor = task_of(run, "collision_monitor");
  // Flown path statistics: the logger's, else from the trajectory file.
  Eigen::Vector3d forward = scene.goal - scene.start;
  forward = forward.norm() > 1e-9 ? forward.normalized() : Eigen::Vector3d::UnitX();
  // The path statistics stop at the first state that cannot be measured; the logger's
  // figures (every state it saw) count only for a run that never diverged.
  std::size_t measured = 0;
  while (measured < trajectory.size() && measurable(trajectory[measured])) ++measured;
  const bool cut = measured < trajectory.size() || run.outcome.name == "diverged";
  if (cut) f.path_measured_until_s = measured > 0 ? trajectory[measured - 1].t_s : NAN;
  const std::string path_source = cut ? std::string() : logger;
  double distance = 0, mean = 0, m2 = 0, vmax = 0;
  for (std::size_t i = 0; i < measured; ++i) {
    if (i > 0) distance += (trajectory[i].position_m - trajectory[i - 1].position_m).norm();
    const double v = trajectory[i].velocity_mps.dot(forward);
    const double delta = v - mean;
    mean += delta / static_cast<double>(i + 1);
    m2 += delta * (v - mean);
    vmax = std::max(vmax, trajectory[i].velocity_mps.norm());
  }
  const bool any = measured > 0;
  f.distance_m = report_number(run, path_source, "distance_m").value_or(any ? distance : NAN);
  f.forward_speed_mean_mps =
      report_number(run, path_source, "forward_speed_mean_mps").value_or(any ? mean : NAN);
  f.forward_speed_std_mps =
      report_number(run, path_source, "forward_speed_std_mps")
          .value_or(measured > 1 ? std::sqrt(m2 / (measured - 1.0)) : (any ? 0.0 : NAN));
  f.max_speed_mps = report_number(run, path_source, "max_speed_mps").value_or(any ? vmax : NAN);
  f.fallback_count =
      static_cast<std::int64_t>(report_number(run, logger, "fallback_count").value_or(0));
  f.solve_ms_median = report_number(run, logger, "solve_ms_median").value_or(NAN);
  f.solve_ms_p99 = report_number(run, logger, "solve_ms_p99").value_or(NAN);
  f.solve_ms_max = report_number(run, logger, "solve_ms_max").value_or(NAN);
  for (const char* key : {"dropped_trajectory", "dropped_commands", "dropped_horizons",
                          "dropped_point_frames", "dropped_depth_frames", "dropped_in_channels"})
    f.dropped_records += static_cast<std::int64_t>(report_number(run, logger, key).value_or(0));

  const Eigen::Vector3d last = measured == 0 ? scene.start : trajectory[measured - 1].position_m;
  f.goal_distance_m = (last - scene.goal).norm();

  if (const auto c = report_number(run, monitor, "min_clearance_m")) {
    f.min_clearance_m = *c;
    f.min_clearance_source = "collision_monitor";
  } else {
    const std::vector<TrajectorySample> path(trajectory.begin(),
                                             trajectory.begin() + static_cast<long>(measured));
    f.min_clearance_m = min_clearance_along(scene, path, vehicle_radius_m);
    f.min_clearance_source = "trajectory";
  }
  if (f.outcome == "collision") {
    f.contact_m = report_vec3(run, monitor, "contact_position_m");
    if (!f.contact_m) f.contact_m = last;
  }
  return f;
}

std::string FlightSummary::json() const {
  json::Object o;
  o.str("outcome", outcome)
      .integer("exit_code", exit_code)
      .str("detail", detail)
      .num("time_s", time_s)
      .num("target_speed_mps", target_speed_mps)
      .num("distance_m", distance_m)
      .num("forward_speed_mean_mps", forward_speed_mean_mps)
      .num("forward_speed_std_mps", forward_speed_std_mps)
      .num("max_speed_mps", max_speed_mps)
      .num("min_clearance_m", min_clearance_m)
      .str("min_clearance_source", min_clearance_source)
      .num("goal_distance_m", goal_distance_m);
  if (path_measured_until_s) o.num("path_measured_until_s", *path_measured_until_s);
  if (contact_m)
    o.raw("contact_position_m",
          json::array({json::number(contact_m->x()), json::number(contact_m->y()),
                       json::number(contact_m->z())}));
  o.integer("fallback_count", fallback_count)
      .num("solve_ms_median", solve_ms_median)
      .num("solve_ms_p99", solve_ms_p99)
      .num("solve_ms_max", solve_ms_max)
      .integer("deadline_misses", deadline_misses)
      .integer("dropped_records", dropped_records);
  return o.text(2);
}

std::string add_flight_section(const std::string& summary_json, const FlightSummary& flight) {
  const auto close = summary_json.find_last_of('}');
  if (close == std::string::npos) return summary_json;
  std::string head = summary_json.substr(0, close);
  while (!head.empty() && (head.back() == '\n' || head.back() == ' ')) head.pop_back();
  const bool empty_object = !head.empty() && head.back() == '{';
  return head + (empty_object ? "\n" : ",\n") + "  \"flight\": " + flight.json() + "\n}\n";
}

}  // namespace kestrel::flight
