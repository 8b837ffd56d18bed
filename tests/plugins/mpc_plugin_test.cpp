// The `mpc` plugin driven through hand-fed ports (no scheduler): the wiring, the goal
// sources and every fallback (never a crash, always a command and a reason).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "executive/base/pool.hpp"
#include "executive/plugin.hpp"
#include "executive/testing.hpp"
#include "models/obstacle_map/obstacle_map.hpp"
#include "models/quadrotor/quadrotor.hpp"
#include "plugins/messages/messages.hpp"
#include "tests/plugins/mpc_test_util.hpp"

namespace kestrel {
namespace {

using testing::Feed;

class CountingDiagnostics final : public Diagnostics {
 public:
  void warn(std::string_view, std::string_view message) override {
    ++count;
    last = std::string(message);
  }
  int count = 0;
  std::string last;
};

struct Harness {
  explicit Harness(const std::string& params_yaml = "", const std::string& shared_yaml = "",
                   const std::vector<std::string>& faults = {})
      : ctx("mpc", params_yaml.empty() ? Params() : Params::from_text(params_yaml, "test"),
            33'333'333, "",
            shared_yaml.empty() ? Params() : Params::from_text(shared_yaml, "shared")),
        maps(4) {
    for (const auto& f : faults) {
      triggers.push_back(std::make_unique<FaultTrigger>(parse_fault_string(f)));
      ctx.add_fault(triggers.back().get());
    }
    plugin = PluginRegistry::instance().create("mpc");
    plugin->configure(ctx);
    ctx.find_input<msg::VehicleState>("state")->bind(&state);
    ctx.find_input<msg::ObstacleSnapshot>("obstacles")->bind(&obstacles);
    command = ctx.find_output<msg::AccelerationCommand>("command");
    horizon = ctx.find_output<msg::PredictedHorizon>("horizon");
    status = ctx.find_output<msg::MpcStatus>("status");
  }
  void bind_goal() { ctx.find_input<msg::Goal>("goal")->bind(&goal); }
  void push_snapshot(const std::vector<Eigen::Vector3d>& pts,
                     const std::vector<Eigen::Vector3d>& edges, bool blind = false) {
    auto slot = maps.acquire();
    ASSERT_TRUE(slot);
    slot.value->build_from_points(pts, edges, blind);
    obstacles.push(msg::ObstacleSnapshot{0, slot.handle});
  }
  void step(std::int64_t k = 0) {
    command->clear_staged();
    horizon->clear_staged();
    status->clear_staged();
    StepContext sc = testing::step_at(k * 33'333'333, 33'333'333, k);
    sc.diagnostics = &diagnostics;
    plugin->step(sc);
    ASSERT_EQ(command->staged().size(), 1u);
    ASSERT_EQ(status->staged().size(), 1u);
  }
  const msg::AccelerationCommand& cmd() const { return command->staged().back(); }
  const msg::MpcStatus& stat() const { return status->staged().back(); }

  std::vector<std::unique_ptr<FaultTrigger>> triggers;
  PluginContext ctx;
  Pool<models::ObstacleMap> maps;
  std::unique_ptr<Plugin> plugin;
  Feed<msg::VehicleState> state;
  Feed<msg::ObstacleSnapshot> obstacles;
  Feed<msg::Goal> goal;
  OutputPort<msg::AccelerationCommand>* command = nullptr;
  OutputPort<msg::PredictedHorizon>* horizon = nullptr;
  OutputPort<msg::MpcStatus>* status = nullptr;
  CountingDiagnostics diagnostics;
};

msg::VehicleState moving_state() {
  msg::VehicleState s;
  s.position_m = Eigen::Vector3d(0, 0, 1);
  s.velocity_mps = Eigen::Vector3d(2, 0.5, -0.2);
  s.thrust_accel_mps2 = Eigen::Vector3d(0.5, 0, 10);
  return s;
}

// a = -kp v - kd (a - g e_z) + g e_z with the shipped gains (not clamped at moving_state)
Eigen::Vector3d expected_brake(const msg::VehicleState& s) {
  const mpc::MpcSettings shipped = mpc::load_mpc_settings(mpc::mpc_default_params());
  const Eigen::Vector3d g(0, 0, 9.81);
  return -shipped.brake_kp_per_s * s.velocity_mps - shipped.brake_kd * (s.thrust_accel_mps2 - g) +
         g;
}

TEST(MpcPlugin, IsRegisteredWithItsPorts) {
  Harness h;
  EXPECT_NE(h.ctx.find_input<msg::Goal>("goal"), nullptr);
  EXPECT_NE(h.horizon, nullptr);
}

TEST(MpcPlugin, NoStateYetHoldsHover) {
  Harness h;
  h.step();
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kNoState);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kHold);
  EXPECT_EQ(h.cmd().accel_mps2, Eigen::Vector3d(0, 0, 9.81));
}

TEST(MpcPlugin, NanStateBrakesWithReason) {
  Harness h;
  msg::VehicleState s = moving_state();
  s.velocity_mps.x() = std::numeric_limits<double>::quiet_NaN();
  h.state.push(s);
  h.push_snapshot({{5, 0, 1}}, {});
  h.step();
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kBadState);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kBrake);
  EXPECT_TRUE(h.cmd().accel_mps2.allFinite());
  EXPECT_EQ(h.diagnostics.count, 1);
}

TEST(MpcPlugin, NoSnapshotBrakes) {
  Harness h;
  h.state.push(moving_state());
  h.step();
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kNoSnapshot);
  EXPECT_LT((h.cmd().accel_mps2 - expected_brake(moving_state())).norm(), 1e-12);
}

// The plugin's report field (an integer) after the steps so far.
std::int64_t reported(const Harness& h, const std::string& key) {
  Report r;
  h.plugin->report(r);
  for (const auto& [k, v] : r.fields())
    if (k == key) return std::stoll(v);
  ADD_FAILURE() << "no report field " << key;
  return -1;
}

TEST(MpcPlugin, AnOldSnapshotBrakesAYoungOneIsPlannedFrom) {
  Harness h;
  // Snapshot captured at 0; the state always fresh. At 66.7 ms (2 frames) it is planned
  // from; at 133 ms (4 frames, > max_snapshot_age_s 0.1 s) the MPC brakes.
  h.push_snapshot({{5, 0, 1}}, {});
  msg::VehicleState s = moving_state();
  s.t_ns = 2 * 33'333'333;
  h.state.push(s);
  h.step(2);
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kNone);
  s.t_ns = 4 * 33'333'333;
  h.state.push(s);
  h.step(4);
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kStaleSnapshot);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kBrake);
  EXPECT_LT((h.cmd().accel_mps2 - expected_brake(s)).norm(), 1e-12);
  EXPECT_NE(h.diagnostics.last.find("older than max_snapshot_age_s"), std::string::npos);
  EXPECT_EQ(reported(h, "mpc_fallback_stale_snapshot"), 1);
}

TEST(MpcPlugin, AnOldStateBrakes) {
  Harness h;
  h.push_snapshot({{5, 0, 1}}, {});
  h.state.push(moving_state());  // t_ns 0
  h.step(1);                     // 33 ms old: planned from
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kNone);
  h.step(2);  // 66.7 ms > max_state_age_s 0.05 s
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kStaleState);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kBrake);
  EXPECT_LT((h.cmd().accel_mps2 - expected_brake(moving_state())).norm(), 1e-12);
  EXPECT_EQ(reported(h, "mpc_fallback_stale_state"), 1);
}

TEST(MpcPlugin, AgeLimitsAreParameters) {
  Harness h("{max_snapshot_age_s: 0.5, max_state_age_s: 0.5}");
  h.push_snapshot({{5, 0, 1}}, {});
  h.state.push(moving_state());
  h.step(12);  // 400 ms old, both
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kNone);
  EXPECT_THROW(Harness("{max_state_age_s: 0}"), ConfigError);
}

TEST(MpcPlugin, ANonFiniteSolutionBrakesAsAFailedSolve) {
  Harness h("", "", {"nonfinite_solution@mpc,at_s=0.03"});
  h.state.push(moving_state());
  h.push_snapshot({{5, 0, 1}}, {});
  h.step(0);  // before the fault's time: planned
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kNone);
  msg::VehicleState s = moving_state();
  s.t_ns = 33'333'333;
  h.state.push(s);
  h.step(1);
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kSolverFailed);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kBrake);
  EXPECT_TRUE(h.cmd().accel_mps2.allFinite());
  EXPECT_EQ(h.triggers[0]->fired(), 1u);
}

TEST(MpcPlugin, BlindSnapshotBrakesNeverFliesBlind) {
  Harness h;
  h.state.push(moving_state());
  h.push_snapshot({}, {}, /*blind=*/true);
  h.step();
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kBlind);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kBrake);
  EXPECT_LT((h.cmd().accel_mps2 - expected_brake(moving_state())).norm(), 1e-12);
}

TEST(MpcPlugin, FallbackWarningsAreRateLimited) {
  // The inputs are pushed once: ages far beyond the staleness limits must not matter here.
  Harness h("{max_state_age_s: 10, max_snapshot_age_s: 10}");
  h.state.push(moving_state());
  h.push_snapshot({}, {}, true);
  for (int k = 0; k < 45; ++k) h.step(k);  // 1.5 s of blind frames at 30 Hz
  EXPECT_EQ(h.diagnostics.count, 2);       // at 0 s and after warning_interval_s = 1 s
  EXPECT_NE(h.diagnostics.last.find("blind"), std::string::npos);
}

// The simulated quadrotor braking from 7.5 m/s along a heading 0.45 rad right of its yaw (as
// in dead_end scene seed 1002 at 10 m/s, noisy) under the plugin's brake, blind frames at
// 30 Hz for 1.5 s. Returns how far the plant's yaw turned from the first brake step to
// the stop. `measured_yaw_fed_back`: each brake command carries the yaw just measured
// (what consecutive brakes sent before the hold).
double yaw_turned_while_braking(bool measured_yaw_fed_back) {
  Harness h("{max_state_age_s: 10, max_snapshot_age_s: 10}");
  h.push_snapshot({}, {}, true);
  models::QuadrotorPlant plant(models::load_quadrotor_params());
  const double yaw0 = 0.37;
  plant.reset(0, Eigen::Vector3d(0, 0, 1.5), yaw0);
  const Nanoseconds frame = 33'333'333;
  Nanoseconds t = 0;
  // Up to ~7.5 m/s along heading 0.11 (1 s).
  for (; t < 30 * frame; t += frame) {
    plant.command(t, {Eigen::Vector3d(9 * std::cos(0.11), 9 * std::sin(0.11), 9.81), yaw0});
    plant.advance_to(t + frame);
  }
  const double first_yaw = plant.state().yaw_rad();
  for (std::int64_t k = 0; k < 45; ++k, t += frame) {
    const models::QuadrotorState q = plant.state();
    msg::VehicleState s;
    s.t_ns = t;
    s.position_m = q.position_m;
    s.velocity_mps = q.velocity_mps;
    s.thrust_accel_mps2 = q.thrust_accel_mps2();
    s.yaw_rad = q.yaw_rad();
    h.state.push(s);
    h.step(k);
    EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kBlind);
    plant.command(t, {h.cmd().accel_mps2, measured_yaw_fed_back ? s.yaw_rad : h.cmd().yaw_rad});
    plant.advance_to(t + frame);
  }
  EXPECT_LT(plant.state().velocity_mps.norm(), 0.5);  // stopped
  return plant.state().yaw_rad() - first_yaw;
}

TEST(MpcPlugin, ConsecutiveBrakesHoldTheYawTheFirstOneHad) {
  // The brake's own yaw command: held, the camera is back on what the vehicle braked for
  // (under the tilt the heading of body x swings up to 0.4 rad and returns).
  EXPECT_NEAR(yaw_turned_while_braking(false), 0.0, 0.02);
  // The check is sharp: the measured yaw fed back ratchets 62 deg toward the pure-roll
  // attitude (90 deg off the braking direction); in the flight the camera turned to the
  // pocket's side wall, the keyframes of the other side were dropped as behind the
  // vehicle, and the MPC then accelerated into that side at 10 m/s^2.
  EXPECT_GT(yaw_turned_while_braking(true), 0.9);
}

TEST(MpcPlugin, InjectedSolverFailureBrakesWithReason) {
  Harness h("", "", {"solve_fail@mpc"});
  h.state.push(moving_state());
  h.push_snapshot({{5, 0, 1}}, {});
  h.step();
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kSolverFailed);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kBrake);
  EXPECT_LT((h.cmd().accel_mps2 - expected_brake(moving_state())).norm(), 1e-12);
}

TEST(MpcPlugin, PillarSnapshotGivesASafePlanFromTheGoalPort) {
  Harness h;
  h.bind_goal();
  msg::VehicleState s;
  s.position_m = Eigen::Vector3d(0, 0, 1);
  h.state.push(s);
  h.goal.push(msg::Goal{Eigen::Vector3d(8, 0.1, 1), 2.0, false});
  h.push_snapshot(mpc::test::cylinder_points(3, 0, 0.3, 0, 3, 16, 24),
                  mpc::test::cylinder_points(3, 0, 0.8, 0, 3, 16, 24));
  h.step();
  EXPECT_EQ(h.stat().fallback, msg::MpcFallback::kNone);
  EXPECT_EQ(h.cmd().source, msg::CommandSource::kMpc);
  EXPECT_GT(h.stat().iterations, 0);
  EXPECT_GE(h.stat().rounds, 1);
  EXPECT_GE(h.stat().predicted_clearance_m, 0.25);
  ASSERT_EQ(h.horizon->staged().size(), 1u);
  const auto& hz = h.horizon->staged().back();
  EXPECT_EQ(hz.steps, 30);
  EXPECT_GT(hz.position_m[30].x(), 0.1) << "the plan moves toward the goal";
  EXPECT_GT(h.cmd().accel_mps2.x(), 0.0);
}

TEST(MpcPlugin, GoalFromTheSceneFileWhenNoPortOrParam) {
  const std::string path = std::string(KESTREL_BINARY_DIR) + "/mpc_plugin_test_scene.yaml";
  {
    std::ofstream f(path);
    f << "# a scene: only the goal matters to the MPC\nstart: [0, 0, 1]\ngoal: [0, 6, 1]\n";
  }
  Harness h("", "scene_file: " + path + "\nspeed_mps: 3.0\n");
  msg::VehicleState s;
  s.position_m = Eigen::Vector3d(0, 0, 1);
  h.state.push(s);
  h.push_snapshot({{20, 20, 20}}, {});
  h.step();
  ASSERT_EQ(h.stat().fallback, msg::MpcFallback::kNone);
  EXPECT_GT(h.cmd().accel_mps2.y(), 1.0) << "accelerates toward +y (the scene's goal)";
  EXPECT_LT(std::abs(h.cmd().accel_mps2.x()), 0.5);
}

TEST(MpcPlugin, UnknownParameterIsAConfigError) {
  EXPECT_THROW(Harness h("lamda: 1.0"), ConfigError);
}

}  // namespace
}  // namespace kestrel
