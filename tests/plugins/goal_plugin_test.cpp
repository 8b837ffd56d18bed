// The goal task fed by hand: the goal moves along the scene's arc at the vehicle's rate,
// lead_m ahead of it, never back, and stops at the scene's goal; a clockwise arc; errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "executive/base/error.hpp"
#include "executive/testing.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"
#include "plugins/goal/goal_plugin.hpp"

namespace km = kestrel::models;
using Eigen::Vector2d;
using Eigen::Vector3d;
using kestrel::msg::Goal;
using kestrel::msg::VehicleState;

namespace {

std::string write_scene(const km::Scene& scene, const std::string& name) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("kestrel_goal_" + name + ".yaml")).string();
  km::save_scene(scene, path);
  return path;
}

struct Harness {
  kestrel::goal::GoalPlugin plugin;
  kestrel::PluginContext ctx;
  kestrel::testing::Feed<VehicleState> state;
  explicit Harness(const std::string& scene_file, const std::string& params = "{}")
      : ctx("goal", kestrel::Params::from_text(params, "test", "goal"), 33'333'333, "",
            kestrel::Params::from_text("scene_file: " + scene_file + "\n", "shared")) {
    plugin.configure(ctx);
    ctx.find_input<VehicleState>("state")->bind(&state);
  }
  // One step; the goal it published.
  Goal step(std::int64_t k) {
    auto* out = ctx.find_output<Goal>("goal");
    out->clear_staged();
    plugin.step(kestrel::testing::step_at(k * 33'333'333));
    EXPECT_EQ(out->staged().size(), 1u);
    return out->staged().back();
  }
};

// The corridor: centre (0, 30), radius 30, left turn, 60 m of arc.
km::Scene corridor() {
  km::ProceduralOptions o;
  o.kind = "corridor";
  o.seed = 3;
  return km::generate_scene(o);
}

// Turn angle of p about the centre from the start (the corridor starts at angle -pi/2).
double arc_m(const Vector3d& p) {
  const Vector2d d = p.head<2>() - Vector2d(0, 30);
  return 30.0 * (std::atan2(d.y(), d.x()) + M_PI / 2);
}

TEST(GoalArc, PathRunsFromStartToGoalOnTheCircle) {
  const km::Scene s = corridor();
  Harness h(write_scene(s, "path"));
  const auto& path = h.plugin.path();
  EXPECT_NEAR(path.radius_m(), 30.0, 1e-9);
  EXPECT_NEAR(path.length_m(), 60.0,
              1e-2);  // the generator's goal at arc length 60 m (rounded to 0.1 mm)
  EXPECT_LT((path.point(0) - s.start).norm(), 1e-9);
  EXPECT_LT((path.point(path.length_m()) - s.goal).norm(), 1e-3);
  for (double sm = 0; sm <= 60; sm += 7.5) {
    const Vector3d p = path.point(sm);
    EXPECT_NEAR((p.head<2>() - Vector2d(0, 30)).norm(), 30.0, 1e-9);
    EXPECT_NEAR(arc_m(p), sm, 1e-6);
    EXPECT_NEAR(p.z(), s.start.z(), 1e-9);
  }
}

TEST(GoalArc, MovesAtTheVehiclesRateLeadAheadAndStopsAtTheGoal) {
  const km::Scene s = corridor();
  Harness h(write_scene(s, "rate"), "{lead_m: 10}");
  // No state yet: lead_m along the arc from the start.
  EXPECT_NEAR(arc_m(h.step(0).position_m), 10.0, 1e-6);
  // The vehicle flies the centre line at 7 m/s, 30 Hz steps.
  const double v = 7.0, dt = 1.0 / 30;
  double previous_goal_arc = -1;
  int at_end = 0;
  for (int k = 1; k <= 300; ++k) {
    const double s_vehicle = std::min(60.0, v * dt * k);
    VehicleState st;
    st.position_m =
        Vector3d(30 * std::sin(s_vehicle / 30), 30 - 30 * std::cos(s_vehicle / 30), 1.5);
    h.state.push(st);
    const Goal g = h.step(k);
    const double s_goal = arc_m(g.position_m);
    EXPECT_NEAR((g.position_m.head<2>() - Vector2d(0, 30)).norm(), 30.0, 1e-9)
        << "off the arc at step " << k;
    EXPECT_FALSE(g.forward_task);
    EXPECT_EQ(g.desired_speed_mps, 0.0);  // the MPC keeps its own speed
    EXPECT_NEAR(h.plugin.vehicle_arc_m(), s_vehicle, 1e-6);
    if (s_vehicle + 10 < 60.0 - 1e-2) {
      EXPECT_NEAR(s_goal, s_vehicle + 10, 1e-6) << "step " << k;  // lead_m ahead
      if (previous_goal_arc >= 0) {
        EXPECT_NEAR((s_goal - previous_goal_arc) / dt, v, 1e-4);  // the rate
      }
    } else {
      EXPECT_LT((g.position_m - s.goal).norm(), 1e-3) << "step " << k;  // held at the goal
      ++at_end;
    }
    EXPECT_GE(s_goal, s_vehicle);  // ahead
    previous_goal_arc = s_goal;
  }
  EXPECT_EQ(at_end, 300 - 214);  // the goal reaches the end when the vehicle is lead_m short of it
                                 // (7 m/s: step 215)
}

TEST(GoalArc, ClockwiseArcAndNeverMovesBack) {
  km::Scene s;
  s.start = {0, 0, 2};
  s.goal = {-10, 10, 4};  // a right turn about (0, 10): from angle -90 deg to 180 deg
  s.goal_arc = km::GoalArc{Vector2d(0, 10), false};
  Harness h(write_scene(s, "right"), "{lead_m: 5}");
  const auto& path = h.plugin.path();
  // Clockwise from angle -90 deg to 180 deg: 90 deg of arc, 15.7 m.
  EXPECT_NEAR(path.length_m(), 10 * M_PI / 2, 1e-9);
  EXPECT_LT((path.point(path.length_m()) - s.goal).norm(), 1e-9);
  EXPECT_NEAR(path.point(0.5 * path.length_m()).z(), 3.0, 1e-9);  // height interpolated
  // The first clockwise point: x < 0 just after the start.
  EXPECT_LT(path.point(1.0).x(), 0.0);
  VehicleState st;
  st.position_m = path.point(4.0);
  h.state.push(st);
  const Goal ahead = h.step(1);
  EXPECT_LT((ahead.position_m - path.point(9.0)).norm(), 1e-9);
  // The vehicle is pushed back to the start: the goal stays where it was.
  st.position_m = s.start;
  h.state.push(st);
  EXPECT_LT((h.step(2).position_m - path.point(9.0)).norm(), 1e-9);
}

TEST(GoalArc, UnwrapsPastHalfATurn) {
  km::Scene s;  // 300 deg of a left turn about (0, 20), radius 20
  s.start = {0, 0, 1};
  const double end = -M_PI / 2 + 300 * M_PI / 180;
  s.goal = {20 * std::cos(end), 20 + 20 * std::sin(end), 1};
  s.goal_arc = km::GoalArc{Vector2d(0, 20), true};
  Harness h(write_scene(s, "unwrap"), "{lead_m: 1}");
  EXPECT_NEAR(h.plugin.path().length_m(), 20 * 300 * M_PI / 180, 1e-6);
  for (int deg = 0; deg <= 290; deg += 10) {
    VehicleState st;
    st.position_m = h.plugin.path().point(20 * deg * M_PI / 180);
    h.state.push(st);
    const Goal g = h.step(deg);
    EXPECT_NEAR(h.plugin.vehicle_arc_m(), 20 * deg * M_PI / 180, 1e-6) << deg << " deg";
    EXPECT_LT((g.position_m - h.plugin.path().point(20 * deg * M_PI / 180 + 1)).norm(), 1e-6)
        << deg << " deg";
  }
}

TEST(GoalArc, ConfigErrorsNameWhatIsMissing) {
  km::Scene s;  // no goal_arc
  const std::string file = write_scene(s, "plain");
  try {
    Harness h(file);
    FAIL() << "no error for a scene without goal_arc";
  } catch (const kestrel::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no goal_arc"), std::string::npos) << e.what();
  }
  const std::string arc_file = write_scene(corridor(), "lead");
  EXPECT_THROW(Harness(arc_file, "{lead_m: -1}"), kestrel::ConfigError);
  EXPECT_THROW(Harness(arc_file, "{lead: 3}"), kestrel::ConfigError);  // unknown key
}

}  // namespace
