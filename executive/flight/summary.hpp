#pragma once
// What a flight came to, from its run: the `flight` section of summary.json and the
// short summary `kestrel run` prints (docs/flight.md).
//
// Sources, in order of trust: the collision monitor's report (FCL clearance, contact),
// the logger's report (distance, forward speed, MPC solve times and fallbacks), and the
// run folder's trajectory.csv against the scene (exact point-to-primitive distances) for
// what a report lacks. An outcome "completed" (the schedule's duration ran out before the
// monitor ended the run) is a timeout.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "executive/flight/run_folder.hpp"
#include "executive/runner.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::flight {

struct FlightSummary {
  std::string outcome;  // reached | collision | timeout | the run's own outcome name
  int exit_code = 1;    // 0 reached, 1 otherwise
  std::string detail;
  double time_s = 0;
  double target_speed_mps = 0;
  double distance_m = 0;
  double forward_speed_mean_mps = 0;
  double forward_speed_std_mps = 0;
  double max_speed_mps = 0;
  double min_clearance_m = 0;        // body surface to the nearest obstacle (radius subtracted)
  std::string min_clearance_source;  // "collision_monitor" or "trajectory"
  double goal_distance_m = 0;        // from the last position
  // Set for a run with a state that cannot be measured (diverged: beyond |x| <= 1e6 m or not
  // finite): the path statistics above stop at the last state before it, at this time (NaN:
  // none before it; the statistics are then NaN, "not measured").
  std::optional<double> path_measured_until_s;
  std::optional<Eigen::Vector3d> contact_m;
  std::int64_t fallback_count = 0;
  double solve_ms_median = 0, solve_ms_p99 = 0, solve_ms_max = 0;
  std::int64_t deadline_misses = 0;
  std::int64_t dropped_records = 0;

  std::string json() const;  // the `flight` object of summary.json
};

// Minimum over samples and obstacles of the surface distance minus the body radius
// (exact for primitives; meshes by their nearest triangle). Also returns where.
double min_clearance_along(const models::Scene& scene,
                           const std::vector<TrajectorySample>& trajectory, double radius_m,
                           Eigen::Vector3d* where = nullptr);

FlightSummary summarize_flight(const RunResult& run, const models::Scene& scene,
                               const std::vector<TrajectorySample>& trajectory,
                               double target_speed_mps, double vehicle_radius_m);

// summary.json text with `"flight": {...}` added as the last field of the root object.
std::string add_flight_section(const std::string& summary_json, const FlightSummary& flight);

}  // namespace kestrel::flight
