// The flight section of summary.json: outcomes, clearances and statistics from the
// plugins' reports, with the trajectory and the scene as the fallback source.
#include "executive/flight/summary.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "executive/base/json.hpp"

namespace kestrel::flight {
namespace {

models::Scene one_tree_scene() {
  models::Scene scene;
  scene.start = Eigen::Vector3d(0, 0, 1.5);
  scene.goal = Eigen::Vector3d(20, 0, 1.5);
  models::Cylinder tree;
  tree.center = Eigen::Vector3d(10, 1.0, 2.5);
  tree.radius_m = 0.3;
  tree.height_m = 5.0;
  scene.obstacles.push_back({tree, 0, ""});
  return scene;
}

std::vector<TrajectorySample> straight(double speed, int n) {
  std::vector<TrajectorySample> out;
  for (int i = 0; i < n; ++i) {
    TrajectorySample s;
    s.t_s = i * 0.1;
    s.position_m = Eigen::Vector3d(speed * s.t_s, 0, 1.5);
    s.velocity_mps = Eigen::Vector3d(speed, 0, 0);
    out.push_back(s);
  }
  return out;
}

RunResult run_with(const std::string& outcome, int exit_code) {
  RunResult r;
  r.outcome.name = outcome;
  r.outcome.exit_code = exit_code;
  r.exit_code = exit_code;
  r.sim_time_ns = 3'000'000'000;
  return r;
}

TEST(FlightSummary, ACompletedRunIsATimeoutAndFails) {
  const FlightSummary f =
      summarize_flight(run_with("completed", 0), one_tree_scene(), straight(2.0, 11), 2.0, 0.1);
  EXPECT_EQ(f.outcome, "timeout");
  EXPECT_EQ(f.exit_code, 1);
}

TEST(FlightSummary, WithoutReportsUsesTheTrajectoryAndTheScene) {
  // Flying along y = 0 past a trunk of radius 0.3 at y = 1: the body (0.1) passes
  // 1 - 0.3 - 0.1 = 0.6 m from it; the ground is 1.5 - 0.1 = 1.4 m below.
  const FlightSummary f =
      summarize_flight(run_with("reached", 0), one_tree_scene(), straight(2.0, 101), 2.0, 0.1);
  EXPECT_EQ(f.outcome, "reached");
  EXPECT_EQ(f.exit_code, 0);
  EXPECT_NEAR(f.min_clearance_m, 0.6, 1e-9);
  EXPECT_EQ(f.min_clearance_source, "trajectory");
  EXPECT_NEAR(f.distance_m, 20.0, 1e-9);
  EXPECT_NEAR(f.forward_speed_mean_mps, 2.0, 1e-12);
  EXPECT_NEAR(f.goal_distance_m, 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(f.time_s, 3.0);
}

TEST(FlightSummary, PrefersTheMonitorAndLoggerReports) {
  RunResult run = run_with("collision", 1);
  TaskSpec monitor;
  monitor.name = "guard";
  monitor.plugin = "collision_monitor";
  TaskSpec logger;
  logger.name = "log";
  logger.plugin = "logger";
  run.schedule.tasks = {monitor, logger};
  Report m;
  m.add("min_clearance_m", -0.05);
  m.add_json("contact_position_m", "[9.5, 0.25, 1.5]");
  Report l;
  l.add("distance_m", 12.5);
  l.add("fallback_count", std::int64_t{4});
  run.reports = {{"guard", m}, {"log", l}};
  const FlightSummary f = summarize_flight(run, one_tree_scene(), straight(2.0, 50), 2.0, 0.1);
  EXPECT_EQ(f.outcome, "collision");
  EXPECT_EQ(f.exit_code, 1);
  EXPECT_DOUBLE_EQ(f.min_clearance_m, -0.05);
  EXPECT_EQ(f.min_clearance_source, "collision_monitor");
  ASSERT_TRUE(f.contact_m.has_value());
  EXPECT_DOUBLE_EQ(f.contact_m->y(), 0.25);
  EXPECT_DOUBLE_EQ(f.distance_m, 12.5);
  EXPECT_EQ(f.fallback_count, 4);
}

TEST(FlightSummary, TheFlightSectionIsAddedToValidJson) {
  const FlightSummary f =
      summarize_flight(run_with("reached", 0), one_tree_scene(), straight(2.0, 11), 2.0, 0.1);
  const std::string text =
      add_flight_section("{\n  \"schedule\": \"forest\",\n  \"clock\": \"sim\"\n}\n", f);
  const json::Value root = json::parse(text, "summary.json");  // throws when not valid JSON
  EXPECT_EQ(root["schedule"].get<std::string>(), "forest");
  EXPECT_EQ(root["flight"]["outcome"].get<std::string>(), "reached");
  EXPECT_EQ(root["flight"]["exit_code"].get<int>(), 0);
}

// A run the collision monitor ended as diverged: the logger's figures saw the 1e20 m state
// (2e20 m "flown"); the summary measures the path up to the last finite state instead.
RunResult diverged_run_with_logger(double logged_distance_m) {
  RunResult run = run_with("diverged", 1);
  TaskSpec logger;
  logger.name = "log";
  logger.plugin = "logger";
  run.schedule.tasks = {logger};
  Report l;
  l.add("distance_m", logged_distance_m);
  l.add("max_speed_mps", 1e22);
  run.reports = {{"log", l}};
  return run;
}

TEST(FlightSummary, ADivergedPathIsMeasuredUpToItsLastFiniteState) {
  std::vector<TrajectorySample> path = straight(2.0, 31);  // 0 .. 3 s, 6 m
  path[21].position_m = Eigen::Vector3d(1e20, 0, 1.5);     // at 2.1 s
  path[22].position_m.x() = NAN;
  const FlightSummary f =
      summarize_flight(diverged_run_with_logger(2e20), one_tree_scene(), path, 2.0, 0.1);
  EXPECT_EQ(f.outcome, "diverged");
  EXPECT_NEAR(f.distance_m, 4.0, 1e-9);  // 0 .. 2.0 s at 2 m/s
  EXPECT_NEAR(f.max_speed_mps, 2.0, 1e-12);
  EXPECT_NEAR(f.forward_speed_mean_mps, 2.0, 1e-12);
  EXPECT_NEAR(f.goal_distance_m, 16.0, 1e-9);  // from x = 4 m, not from 1e20 m
  ASSERT_TRUE(f.path_measured_until_s.has_value());
  EXPECT_NEAR(*f.path_measured_until_s, 2.0, 1e-12);
  const json::Value root = json::parse(add_flight_section("{}", f), "summary.json");
  EXPECT_NEAR(root["flight"]["distance_m"].get<double>(), 4.0, 1e-9);
  EXPECT_NEAR(root["flight"]["path_measured_until_s"].get<double>(), 2.0, 1e-12);
}

TEST(FlightSummary, ADivergedRunWithoutAFiniteStateIsNotMeasured) {
  std::vector<TrajectorySample> path = straight(2.0, 5);
  for (auto& s : path) s.velocity_mps.y() = 1e7;  // beyond the 1e6 limit from the start
  const FlightSummary f =
      summarize_flight(diverged_run_with_logger(1e20), one_tree_scene(), path, 2.0, 0.1);
  EXPECT_TRUE(std::isnan(f.distance_m));
  EXPECT_TRUE(std::isnan(f.max_speed_mps));
  ASSERT_TRUE(f.path_measured_until_s.has_value());
  EXPECT_TRUE(std::isnan(*f.path_measured_until_s));
  const std::string text = add_flight_section("{}", f);
  EXPECT_NE(text.find("\"distance_m\": null"), std::string::npos) << text;
}

TEST(FlightSummary, AFiniteRunHasNoMeasuredUntil) {
  const FlightSummary f =
      summarize_flight(run_with("reached", 0), one_tree_scene(), straight(2.0, 11), 2.0, 0.1);
  EXPECT_FALSE(f.path_measured_until_s.has_value());
  EXPECT_EQ(add_flight_section("{}", f).find("path_measured_until_s"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::flight
