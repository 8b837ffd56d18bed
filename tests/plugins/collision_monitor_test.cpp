// The collision monitor fed by hand (no scheduler): outcomes reached / collision /
// timeout with their exit codes, the contact instant, the minimum clearance against the
// analytic value, tunnelling between states, several states per job.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <string>

#include "executive/testing.hpp"
#include "models/scene/scene.hpp"
#include "plugins/collision_monitor/collision_monitor.hpp"

namespace km = kestrel::models;
using Eigen::Vector3d;
using kestrel::msg::VehicleState;

namespace {

struct RecordingRun final : kestrel::RunControl {
  std::string name;
  int exit_code = -1;
  std::string detail;
  int calls = 0;
  void request_stop(const char* n, int code, const char* d) override {
    if (calls++ == 0) {
      name = n;
      exit_code = code;
      detail = d;
    }
  }
};

km::Obstacle obstacle(const km::Shape& shape) {
  km::Obstacle o;
  o.shape = shape;
  return o;
}

km::Cylinder post(Vector3d c, double r) {
  km::Cylinder cyl;
  cyl.center = c;
  cyl.radius_m = r;
  cyl.height_m = 4.0;
  return cyl;
}

// Start (0, 0, 1), goal (20, 0, 1), ground at z = 0, and the given obstacles.
std::string write_scene(const std::string& name, std::vector<km::Shape> shapes) {
  km::Scene scene;
  scene.name = name;
  scene.start = {0, 0, 1};
  scene.goal = {20, 0, 1};
  scene.ground_plane = true;
  for (auto& s : shapes) scene.obstacles.push_back(obstacle(s));
  const std::string path =
      (std::filesystem::temp_directory_path() / ("kestrel_monitor_" + name + ".yaml")).string();
  km::save_scene(scene, path);
  return path;
}

struct Harness {
  kestrel::PluginContext ctx;
  kestrel::collision_monitor::CollisionMonitorPlugin monitor;
  kestrel::testing::Feed<VehicleState> feed;
  RecordingRun run;
  kestrel::Nanoseconds now = 0;

  explicit Harness(const std::string& scene_path, const std::string& params = "{}")
      : ctx("collision_monitor", kestrel::Params::from_text(params, "test params"), 2'000'000, "",
            kestrel::Params::from_text(
                "scene_file: " + scene_path + "\nspeed_mps: 7.0\nvehicle_radius_m: 0.1\nseed: 3\n",
                "test shared_params")) {
    monitor.configure(ctx);
    ctx.find_input<VehicleState>("state")->bind(&feed);
  }
  void push(const Vector3d& p, kestrel::Nanoseconds t_ns) {
    VehicleState s;
    s.t_ns = t_ns;
    s.position_m = p;
    feed.push(s);
  }
  void step() {
    kestrel::StepContext c = kestrel::testing::step_at(now, 2'000'000);
    c.run = &run;
    monitor.step(c);
    now += 2'000'000;
  }
  // Flies along +x at `speed` m/s from the start, one state per 500 Hz job, until the
  // monitor stops the run or `max_steps`.
  void fly_x(double speed, int max_steps, double y = 0.0) {
    for (int k = 0; k < max_steps && run.calls == 0; ++k) {
      push(Vector3d(speed * 1e-9 * static_cast<double>(now), y, 1.0), now);
      step();
    }
  }
};

}  // namespace

TEST(CollisionMonitor, ReachesTheGoalPastAnObstacleWithTheAnalyticClearance) {
  Harness h(write_scene("beside", {post({10, 1.2, 2}, 0.5)}));  // nearer than the ground (0.9 m)
  h.fly_x(10.0, 2000);
  EXPECT_EQ(h.run.name, "reached");
  EXPECT_EQ(h.run.exit_code, 0);
  EXPECT_EQ(h.run.calls, 1);
  EXPECT_STREQ(h.monitor.outcome(), "reached");
  EXPECT_FALSE(h.monitor.in_contact());
  EXPECT_NEAR(h.monitor.min_clearance_m(), 1.2 - 0.5 - 0.1, 1e-6);
  // Within 5 m of (20, 0, 1): at x = 15, t = 1.5 s.
  EXPECT_NEAR(h.monitor.distance_flown_m(), 15.0, 0.021);
  kestrel::Report report;
  h.monitor.report(report);
  bool has_min_time = false;
  for (const auto& [key, value] : report.fields())
    if (key == "min_clearance_t_s") {
      has_min_time = true;
      // Abreast of the post at x = 10. The location of a minimum is ill-conditioned (the
      // distance is flat there): GJK places it to ~1e-5 m.
      EXPECT_NEAR(std::stod(value), 1.0, 1e-4);
    }
  EXPECT_TRUE(has_min_time);
}

TEST(CollisionMonitor, ContactEndsTheRunAsCollisionAtTheTouchInstant) {
  Harness h(write_scene("hit", {post({10, 0, 2}, 0.5)}));
  h.fly_x(10.0, 2000);
  EXPECT_EQ(h.run.name, "collision");
  EXPECT_EQ(h.run.exit_code, 1);
  EXPECT_NE(h.run.detail.find("cylinder 0"), std::string::npos) << h.run.detail;
  EXPECT_TRUE(h.monitor.in_contact());
  kestrel::Report report;
  h.monitor.report(report);
  for (const auto& [key, value] : report.fields()) {
    if (key == "contact_t_s") {
      EXPECT_NEAR(std::stod(value), 0.94, 1e-9);  // x = 10 - 0.5 - 0.1
    }
    if (key == "contact_obstacle") {
      EXPECT_EQ(value, "\"cylinder 0\"");
    }
  }
}

TEST(CollisionMonitor, TunnellingThroughAThinWallBetweenStatesIsACollision) {
  km::Box wall;
  wall.center = {5, 0, 2};
  wall.size_m = {0.01, 10, 4};
  Harness h(write_scene("wall", {wall}));
  h.push({4, 0, 1}, 0);
  h.push({6, 0, 1}, 2'000'000);  // 1000 m/s: both spheres are 1 m clear of the wall
  h.step();
  EXPECT_EQ(h.run.name, "collision");
}

TEST(CollisionMonitor, AllStatesOfAJobAreChecked) {
  // Ten states arrive in one job (fifo); the third one touches the ground.
  Harness h(write_scene("ground", {}));
  for (int k = 0; k < 10; ++k) h.push({0.01 * k, 0, k == 2 ? 0.05 : 1.0}, k * 2'000'000);
  h.step();
  EXPECT_EQ(h.run.name, "collision");
  EXPECT_NEAR(h.monitor.min_clearance_m(), 0.05 - 0.1, 1e-9);
  EXPECT_EQ(h.monitor.states_checked(), 10);
}

TEST(CollisionMonitor, TimesOutFromTheCourseLengthAndSpeed) {
  Harness h(write_scene("hover", {}));
  // Derived: |goal - start| / speed * 3 + 10 = 20 / 7 * 3 + 10.
  EXPECT_NEAR(h.monitor.timeout_s(), 20.0 / 7.0 * 3.0 + 10.0, 1e-9);
  Harness fixed(write_scene("hover2", {}), "timeout_s: 0.01\n");
  EXPECT_NEAR(fixed.monitor.timeout_s(), 0.01, 1e-12);
  for (int k = 0; k < 10 && fixed.run.calls == 0; ++k) {
    fixed.push({0, 0, 1}, fixed.now);
    fixed.step();
  }
  EXPECT_EQ(fixed.run.name, "timeout");
  EXPECT_EQ(fixed.run.exit_code, 1);
  EXPECT_EQ(fixed.now, 12'000'000);  // the job released at 10 ms stopped it
}

TEST(CollisionMonitor, AStateBeyondTheCoordinateLimitIsDivergedNeverAContact) {
  // A post far off the path: nothing is near. A position of 1e20 m gave a false contact
  // (FCL's distance is meaningless there); NaN likewise cannot be checked.
  for (const double bad : {1e20, 2e6, std::numeric_limits<double>::quiet_NaN()}) {
    Harness h(write_scene("far", {post({10, 30, 2}, 0.5)}));
    h.fly_x(7.0, 10);
    h.push({bad, 0, 1}, h.now);
    h.step();
    EXPECT_EQ(h.run.name, "diverged") << bad;
    EXPECT_EQ(h.run.exit_code, 1);
    EXPECT_NE(h.run.detail.find("cannot be checked"), std::string::npos) << h.run.detail;
    EXPECT_FALSE(h.monitor.in_contact()) << bad;
    EXPECT_EQ(h.monitor.unchecked_states(), 1);
    EXPECT_EQ(h.monitor.states_checked(), 10);
    // Later good states are checked again (the report covers the whole run).
    h.push({0.2, 0, 1}, h.now);
    h.step();
    EXPECT_EQ(h.monitor.states_checked(), 11);
    EXPECT_EQ(h.run.calls, 1);
  }
  // 1e6 m itself is within the limit: checked (and far from the goal, no stop).
  Harness edge(write_scene("edge", {}));
  edge.push({1e6, 0, 1}, 0);
  edge.step();
  EXPECT_EQ(edge.monitor.unchecked_states(), 0);
  EXPECT_EQ(edge.run.calls, 0);
}

TEST(CollisionMonitor, NeedsASceneFile) {
  kestrel::PluginContext ctx("collision_monitor", kestrel::Params(), 2'000'000, "",
                             kestrel::Params::from_text("speed_mps: 7\n", "shared"));
  kestrel::collision_monitor::CollisionMonitorPlugin monitor;
  EXPECT_THROW(monitor.configure(ctx), kestrel::ConfigError);
}

TEST(CollisionMonitor, UnknownParameterIsAnError) {
  EXPECT_THROW(Harness(write_scene("typo", {}), "goal_radius: 3\n"), kestrel::ConfigError);
}

TEST(CollisionMonitor, IsRegisteredByName) {
  EXPECT_TRUE(kestrel::PluginRegistry::instance().contains("collision_monitor"));
}
