// The planner (solver core) in closed loop with its own model on synthetic obstacle point
// lists: free flight, a pillar, a wall with a too-narrow gap, warm vs cold starts, yaw
// wrapping and the fallbacks. Iteration counts are deterministic and asserted; times never.
#include <gtest/gtest.h>
#include <IpUtils.hpp>

#include <cstdio>
#include <limits>

#include "models/point_mass/point_mass.hpp"
#include "plugins/mpc/escape.hpp"
#include "plugins/mpc/mpc_planner.hpp"
#include "tests/plugins/mpc_test_util.hpp"

namespace kestrel::mpc {
namespace {

using models::State;

State hover_at(const Eigen::Vector3d& p, double yaw = 0) {
  State x = State::Zero();
  x.segment<3>(models::kPx) = p;
  x(models::kYaw) = yaw;
  x(models::kAz) = 9.81;
  return x;
}

struct Flight {
  std::vector<State> states;      // actual states, one per control step
  std::vector<PlanResult> plans;  // every step's plan
  int iterations = 0;
  int fallbacks = 0;
  double min_clearance_m = 1e9;  // of the actual positions to the obstacle points
};

// Closed loop: plan, apply the first input over one MPC step with the model's RK4.
Flight fly(MpcPlanner& planner, State x, const Eigen::Vector3d& goal, double speed,
           const PointListSource& source, int steps) {
  Flight f;
  const auto& s = planner.settings();
  for (int i = 0; i < steps; ++i) {
    f.states.push_back(x);
    f.plans.emplace_back();
    PlanResult& r = f.plans.back();
    planner.plan(x, goal, speed, source, r);
    f.iterations += r.iterations;
    if (r.fallback != msg::MpcFallback::kNone) ++f.fallbacks;
    x = models::rk4_step(x, r.command, s.dt_s, s.rk4_substeps, s.model);
    f.min_clearance_m =
        std::min(f.min_clearance_m, source.nearest_distance(x.segment<3>(models::kPx)));
  }
  f.states.push_back(x);
  return f;
}

PointListSource pillar_source() {
  // A pillar of radius 0.3 m at (3, 0); edge points on a dilated ring (radius 0.8 m).
  return PointListSource(test::cylinder_points(3, 0, 0.3, 0, 3, 16, 24),
                         test::cylinder_points(3, 0, 0.8, 0, 3, 16, 24));
}

TEST(MpcPlanner, FreeSpaceConvergesToStraightLineAtDesiredSpeed) {
  MpcPlanner planner(test::default_settings());
  const PointListSource empty;
  const double speed = 3.0;
  Flight f = fly(planner, hover_at({0, 0, 1}), {40, 0, 1}, speed, empty, 90);
  EXPECT_EQ(f.fallbacks, 0);
  const PlanResult& last = f.plans.back();
  for (int k = 1; k <= last.steps; ++k) {
    const State& x = last.states[k];
    EXPECT_NEAR(x(models::kPy), 0.0, 0.02) << "stage " << k;
    EXPECT_NEAR(x(models::kPz), 1.0, 0.02) << "stage " << k;
    EXPECT_NEAR(x(models::kVx), speed, 0.1 * speed) << "stage " << k;
    EXPECT_NEAR(x(models::kVy), 0.0, 0.05) << "stage " << k;
  }
  EXPECT_NEAR(f.states.back()(models::kVx), speed, 0.1 * speed);
}

TEST(MpcPlanner, PillarIsClearedByRadiusPlusSafeDistance) {
  int iterations[2] = {0, 0};
  for (bool edge : {true, false}) {
    SCOPED_TRACE(edge ? "edge adjustment on" : "edge adjustment off");
    MpcSettings s = test::default_settings();
    s.edge_adjustment = edge;
    MpcPlanner planner(s);
    const PointListSource src = pillar_source();
    Flight f = fly(planner, hover_at({0, 0, 1}), {8, 0.1, 1}, 2.0, src, 300);
    EXPECT_GE(f.min_clearance_m, s.collision_distance_m());
    for (const auto& p : f.plans)
      if (p.fallback == msg::MpcFallback::kNone) {
        EXPECT_GE(p.clearance_m, s.collision_distance_m());
      }
    // Without the Edge KD-tree the solver may sit in the local minimum in front of the
    // pillar (paper V-C); with it, the vehicle gets past.
    if (edge) {
      EXPECT_GT(f.states.back()(models::kPx), 4.0) << "did not get past the pillar";
    }
    std::printf("pillar, edge %d: iterations %d, fallbacks %d, min clearance %.3f m\n", edge,
                f.iterations, f.fallbacks, f.min_clearance_m);
    iterations[edge] = f.iterations;
  }
  // Paper Fig. 9: the Edge KD-tree's waypoints are a better initial guess.
  EXPECT_LE(iterations[1], iterations[0]);
}

// A wall across the path with a slot 0.3 m wide: narrower than the vehicle plus margins
// (2 (radius + d_s) = 0.5 m). The vehicle must not pass through the slot: it stops in
// front or goes around the wall's end; it never crosses the wall plane near the slot.
TEST(MpcPlanner, GapNarrowerThanVehiclePlusMarginsIsNotFlownThrough) {
  const MpcSettings s = test::default_settings();
  std::vector<Eigen::Vector3d> wall, edges;
  for (double y = -3; y <= 3.001; y += 0.1)
    for (double z = 0; z <= 3.001; z += 0.1)
      if (std::abs(y) > 0.15) wall.emplace_back(3, y, z);
  // The perception's dilation fills such a slot; the edge points lie beyond the wall ends.
  for (double z = 0; z <= 3.001; z += 0.25) {
    edges.emplace_back(3, 3.6, z);
    edges.emplace_back(3, -3.6, z);
  }
  const PointListSource src(wall, edges);
  MpcPlanner planner(s);
  Flight f = fly(planner, hover_at({0, 0, 1}), {6, 0, 1}, 2.0, src, 150);
  EXPECT_GE(f.min_clearance_m, s.collision_distance_m());
  for (const State& x : f.states)
    if (std::abs(x(models::kPy)) < 1.0) {
      EXPECT_LT(x(models::kPx), 3.0 - s.collision_distance_m())
          << "through the slot at y " << x(models::kPy);
    }
  for (const auto& p : f.plans) {
    if (p.fallback != msg::MpcFallback::kNone) continue;
    for (int k = 1; k <= p.steps; ++k)
      if (std::abs(p.states[k](models::kPy)) < 1.0) {
        EXPECT_LT(p.states[k](models::kPx), 3.0) << "a plan through the slot";
      }
  }
}

// The repulsion radius of the following plans (the stuck escape flies its ways with r_q =
// escape_clearance_m): a pole whose surface is 0.7 m beside the line bends the plan away
// with the paper's r_q 1.0 m, and not at all with 0.45 m (its terms are dropped).
TEST(MpcPlanner, TheRepulsionRadiusCanBeSetForTheFollowingPlans) {
  const MpcSettings s = test::default_settings();
  const PointListSource pole(test::cylinder_points(2, 0.8, 0.1, 0, 3, 16, 24), {});
  const double escape_rq = load_escape_settings(mpc_default_params()).repulsion_radius_m;
  ASSERT_LT(escape_rq, 0.7 - 0.2);  // beyond the softplus cut-off (40 / beta = 0.125 m)
  State x = hover_at({0, 0, 1});
  x(models::kVx) = 2;
  double deviation[2] = {0, 0};
  for (const int i : {0, 1}) {
    MpcPlanner planner(s);
    planner.set_detour(false);
    planner.set_repulsion_radius(i == 0 ? -1.0 : escape_rq);
    PlanResult r;
    planner.plan(x, {10, 0, 1}, 2.0, pole, r);
    ASSERT_EQ(r.fallback, msg::MpcFallback::kNone);
    for (int k = 1; k <= r.steps; ++k)
      deviation[i] = std::max(deviation[i], -r.states[k](models::kPy));
  }
  EXPECT_GT(deviation[0], 0.05) << "r_q 1.0 m: the plan does not bend away from the pole";
  EXPECT_LT(deviation[1], 1e-3) << "r_q " << escape_rq << " m: the pole still repels";
}

// Warm start (shifted previous solution, primal and dual) needs fewer Ipopt iterations
// than a cold start from hover, and than a primal-only warm start (the reference's), on
// the same sequence of states.
TEST(MpcPlanner, WarmStartNeedsFewerIterationsThanCold) {
  const MpcSettings s = test::default_settings();
  const PointListSource src = pillar_source();
  MpcPlanner recorder(s);
  const Flight f = fly(recorder, hover_at({0, 0, 1}), {8, 0.1, 1}, 2.0, src, 60);
  MpcSettings primal_only_settings = s;
  primal_only_settings.ipopt.warm_start_duals = false;
  MpcPlanner warm(s), cold(s), primal_only(primal_only_settings);
  int warm_iters = 0, cold_iters = 0, primal_iters = 0;
  PlanResult r;
  for (std::size_t i = 0; i + 1 < f.states.size(); ++i) {
    warm.plan(f.states[i], {8, 0.1, 1}, 2.0, src, r);
    warm_iters += r.iterations;
    primal_only.plan(f.states[i], {8, 0.1, 1}, 2.0, src, r);
    primal_iters += r.iterations;
    cold.reset_warm_start();
    cold.plan(f.states[i], {8, 0.1, 1}, 2.0, src, r);
    cold_iters += r.iterations;
  }
  std::printf("warm %d, primal-only warm %d, cold %d iterations over %zu steps\n", warm_iters,
              primal_iters, cold_iters, f.states.size() - 1);
  EXPECT_LT(warm_iters, cold_iters);
  EXPECT_LT(warm_iters, primal_iters) << "the dual warm start must pay off";
  EXPECT_EQ(warm_iters, f.iterations) << "iteration counts are deterministic";
}

TEST(MpcPlanner, InjectedSolverFailureBrakes) {
  MpcSettings s = test::default_settings();
  MpcPlanner planner(s);
  planner.set_faults({-1, false});
  State x = hover_at({0, 0, 1});
  x.segment<3>(models::kVx) = Eigen::Vector3d(3, -1, 0.5);
  x.segment<3>(models::kAx) = Eigen::Vector3d(1, 0, 10.5);
  PlanResult r;
  planner.plan(x, {10, 0, 1}, 2.0, PointListSource(), r);
  EXPECT_EQ(r.fallback, msg::MpcFallback::kSolverFailed);
  // a = -kp v - kd (a - g e_z) + g e_z (not clamped at these values)
  const double kp = s.brake_kp_per_s, kd = s.brake_kd;
  const Eigen::Vector3d expected(-kp * 3 - kd * 1, kp * 1, -kp * 0.5 - kd * (10.5 - 9.81) + 9.81);
  ASSERT_LT(expected.head<2>().norm(), s.accel_xy_max_mps2);
  EXPECT_LT((r.command.head<3>() - expected).norm(), 1e-12);
  EXPECT_EQ(r.command(3), 0.0);
}

TEST(MpcPlanner, ANonFiniteSolutionBrakes) {
  MpcPlanner planner(test::default_settings());
  planner.set_faults({0, true});
  State x = hover_at({0, 0, 1});
  x.segment<3>(models::kVx) = Eigen::Vector3d(2, 0, 0);
  PlanResult r;
  planner.plan(x, {10, 0, 1}, 2.0, pillar_source(), r);
  EXPECT_EQ(r.fallback, msg::MpcFallback::kSolverFailed);
  EXPECT_TRUE(r.command.allFinite());
  EXPECT_EQ(r.command.head<3>(), planner.brake(x).head<3>());
  planner.set_faults({});
  planner.plan(x, {10, 0, 1}, 2.0, pillar_source(), r);
  EXPECT_EQ(r.fallback, msg::MpcFallback::kNone);
}

TEST(MpcPlanner, BrakeIsClampedToTheBounds) {
  MpcPlanner planner(test::default_settings());
  State x = hover_at({0, 0, 1});
  x.segment<3>(models::kVx) = Eigen::Vector3d(40, 40, -40);
  const models::Input u = planner.brake(x);
  EXPECT_LE(u.head<2>().norm(), 10.0 + 1e-12);
  EXPECT_LE(u(2), 15.0);
  EXPECT_GE(u(2), 5.0);
}

TEST(MpcPlanner, CommandedYawDoesNotJumpAcrossPi) {
  MpcPlanner planner(test::default_settings());
  // Heading at yaw 3.1, goal straight behind-left at heading -3.1 (0.083 rad away across pi).
  const State x = hover_at({0, 0, 1}, 3.1);
  const Eigen::Vector3d goal(10 * std::cos(-3.1), 10 * std::sin(-3.1), 1);
  PlanResult r;
  planner.plan(x, goal, 2.0, PointListSource(), r);
  ASSERT_EQ(r.fallback, msg::MpcFallback::kNone);
  // The command leads the lagged yaw a little, but stays next to +-pi (no turn through 0).
  EXPECT_LT(std::abs(models::wrap_angle(r.command(3) - (-3.1))), 0.5);
  for (int k = 0; k <= r.steps; ++k) {
    EXPECT_GT(r.states[k](models::kYaw), 3.05) << k;
    EXPECT_LT(r.states[k](models::kYaw), 3.45) << k;
  }
}

// A large heading change (150 deg, e.g. a detour switching sides): the sent yaw command
// leads the yaw by at most the bound and turns the same (short) way as the heading error,
// so an attitude loop that takes the shortest way to the command turns the right way.
TEST(MpcPlanner, YawCommandLeadIsBoundedAndTurnsTheShortWay) {
  const MpcSettings s = test::default_settings();
  MpcPlanner planner(s);
  for (double yaw : {0.0, 2.0, -2.8}) {
    SCOPED_TRACE(yaw);
    const double heading = models::wrap_angle(yaw + 2.6);  // 150 deg to the left
    const State x = hover_at({0, 0, 1}, yaw);
    const Eigen::Vector3d goal(20 * std::cos(heading), 20 * std::sin(heading), 1);
    PlanResult r;
    planner.reset_warm_start();
    planner.plan(x, goal, 2.0, PointListSource(), r);
    ASSERT_EQ(r.fallback, msg::MpcFallback::kNone);
    const double turn = models::wrap_angle(r.command(3) - yaw);
    EXPECT_GT(turn, 0.5) << "should turn left, toward the heading";
    EXPECT_LE(turn, s.yaw_command_max_lead_rad + 1e-12);
  }
}

// The brake stops within 1.5 x the distance the bound allows: from speed v at |a| <= a_max
// the shortest stop is v^2 / (2 a_max), plus what the acceleration lag costs (the model's
// a responds at 6.1 1/s: ~v / 6.1 m more); the 1.5 covers the proportional tail below
// a_max / kp. The reference's kp = 0.3 needs several times more.
TEST(MpcPlanner, BrakeStopsWithinTheBoundedDistance) {
  for (double v0 : {5.0, 12.0}) {
    SCOPED_TRACE(v0);
    double distance[2] = {0, 0};
    for (int reference = 0; reference < 2; ++reference) {
      MpcSettings s = test::default_settings();
      if (reference) s.brake_kp_per_s = 0.3;
      const MpcPlanner planner(s);
      State x = hover_at({0, 0, 1});
      x(models::kVx) = v0;
      int steps = 0;
      for (; steps < 3000 && x.segment<3>(models::kVx).norm() > 0.05; ++steps)
        x = models::rk4_step(x, planner.brake(x), s.dt_s, s.rk4_substeps, s.model);
      EXPECT_LT(steps, 3000) << "never stopped";
      distance[reference] = x(models::kPx);
    }
    const double bound = 1.5 * (v0 * v0 / (2 * 10.0) + v0 / 6.1);
    std::printf("brake from %.0f m/s: %.2f m (kp 2.5), %.2f m (kp 0.3), bound %.2f m\n", v0,
                distance[0], distance[1], bound);
    EXPECT_LT(distance[0], bound);
    EXPECT_GT(distance[1], 2 * bound) << "the reference gain should be much slower";
  }
}

// The drag feed-forward equals the drag term of the point-mass model (its own body axes
// and R D R^T v, differentiated independently): the derivative with drag on, minus the
// derivative with drag off, is -feedforward.
TEST(MpcPlanner, DragFeedforwardMatchesTheModelsDragTerm) {
  MpcSettings s = test::default_settings();
  s.drag_compensation_per_s = Eigen::Vector3d(0.35, 0.3, 0.1);
  const MpcPlanner planner(s);
  models::PointMassParams with_drag = s.model;
  with_drag.drag_per_s = s.drag_compensation_per_s;
  State x = hover_at({1, 2, 3}, 0.7);
  x.segment<3>(models::kVx) = Eigen::Vector3d(6, -2, 1);
  x.segment<3>(models::kAx) = Eigen::Vector3d(3, 2, 9);
  const models::Input u = models::Input(0, 0, 9.81, 0);
  const State d_drag = models::point_mass_derivative(x, u, with_drag);
  const State d_free = models::point_mass_derivative(x, u, s.model);
  const Eigen::Vector3d model_drag =
      d_free.segment<3>(models::kVx) - d_drag.segment<3>(models::kVx);
  EXPECT_LT((planner.drag_feedforward(x) - model_drag).norm(), 1e-10)
      << planner.drag_feedforward(x).transpose() << " vs " << model_drag.transpose();
}

// On a plant WITH drag (the point-mass model with the drag term on; the planner's model
// has none), the feed-forward brings the steady speed of a free straight flight to the
// desired speed; without it the vehicle settles well below.
TEST(MpcPlanner, DragFeedforwardReachesTheDesiredSpeed) {
  const double speed = 7.0;
  double settled[2] = {0, 0};
  for (int compensate = 0; compensate < 2; ++compensate) {
    MpcSettings s = test::default_settings();
    const Eigen::Vector3d drag(0.35, 0.35, 0.1);
    if (compensate) s.drag_compensation_per_s = drag;
    models::PointMassParams plant = s.model;
    plant.drag_per_s = drag;
    MpcPlanner planner(s);
    State x = hover_at({0, 0, 1});
    PlanResult r;
    for (int i = 0; i < 150; ++i) {  // 5 s
      planner.plan(x, {200, 0, 1}, speed, PointListSource(), r);
      ASSERT_EQ(r.fallback, msg::MpcFallback::kNone);
      x = models::rk4_step(x, r.command, s.dt_s, s.rk4_substeps, plant);
    }
    settled[compensate] = x(models::kVx);
  }
  std::printf("settled speed at %.0f m/s: %.2f m/s without, %.2f m/s with drag feed-forward\n",
              speed, settled[0], settled[1]);
  EXPECT_NEAR(settled[1], speed, 0.05 * speed);
  EXPECT_LT(settled[0], 0.9 * speed);
}

// The forward acceleration limit cuts only the component along the heading, only while the
// vehicle moves forward: lateral and vertical components stay, and a forward command that
// brakes a vehicle moving backward (camera to the rear) is not cut.
TEST(MpcPlanner, ForwardAccelerationIsCutAlongTheHeadingOnlyWhileMovingForward) {
  MpcSettings s = test::default_settings();
  s.accel_forward_max_mps2 = 4.0;
  const MpcPlanner planner(s);
  const double yaw = 0.6;
  const Eigen::Vector2d heading(std::cos(yaw), std::sin(yaw)), left(-heading.y(), heading.x());
  State x = hover_at({0, 0, 1}, yaw);
  x.segment<2>(models::kVx) = 3.0 * heading + 1.0 * left;
  Eigen::Vector3d a;
  a << 7.0 * heading + 5.0 * left, 11.0;
  const Eigen::Vector3d cut = planner.limit_forward_accel(a, x);
  EXPECT_NEAR(cut.head<2>().dot(heading), 4.0, 1e-12);
  EXPECT_NEAR(cut.head<2>().dot(left), 5.0, 1e-12);
  EXPECT_EQ(cut(2), 11.0);
  Eigen::Vector3d within = a;
  within.head<2>() = 3.5 * heading + 5.0 * left;
  EXPECT_EQ(planner.limit_forward_accel(within, x), within);
  Eigen::Vector3d braking = a;
  braking.head<2>() = -9.0 * heading;
  EXPECT_EQ(planner.limit_forward_accel(braking, x), braking);
  x.segment<2>(models::kVx) = -2.0 * heading;  // backward: forward is braking
  EXPECT_EQ(planner.limit_forward_accel(a, x), a);
  // At the xy bound the limit is off, even on the box's diagonal beyond the bound.
  s.accel_forward_max_mps2 = s.accel_xy_max_mps2;
  const MpcPlanner off(s);
  x.segment<2>(models::kVx) = 3.0 * heading;
  Eigen::Vector3d diagonal(10, 10, 9.81);
  EXPECT_EQ(off.limit_forward_accel(diagonal, hover_at({0, 0, 1}, M_PI / 4)), diagonal);
}

// Closed loop from hover toward a goal 60 m ahead at 10 m/s: with the limit (mpc.yaml's
// 4.6 m/s^2) no sent command tilts the vehicle forward by more than atan(4.6 / a_z) and
// the speed is still reached; with the limit off (the reference) the first commands ask
// for the full 10 m/s^2 forward, a 45 deg nose-down tilt.
TEST(MpcPlanner, TheForwardLimitKeepsTheTiltWithinTheViewAndStillReachesTheSpeed) {
  double max_forward[2] = {0, 0}, speed_at_3s[2] = {0, 0};
  for (int limited = 0; limited < 2; ++limited) {
    MpcSettings s = test::default_settings();
    ASSERT_NEAR(s.accel_forward_max_mps2, 4.6, 1e-12) << "mpc.yaml's value";
    if (!limited) s.accel_forward_max_mps2 = s.accel_xy_max_mps2;
    MpcPlanner planner(s);
    State x = hover_at({0, 0, 1});
    PlanResult r;
    for (int i = 0; i < 90; ++i) {  // 3 s
      planner.plan(x, {60, 0, 1}, 10.0, PointListSource(), r);
      ASSERT_EQ(r.fallback, msg::MpcFallback::kNone) << "step " << i;
      max_forward[limited] = std::max(max_forward[limited], r.command(0));
      x = models::rk4_step(x, r.command, s.dt_s, s.rk4_substeps, s.model);
    }
    speed_at_3s[limited] = x(models::kVx);
  }
  std::printf("forward command max %.2f / %.2f m/s^2, speed at 3 s %.2f / %.2f m/s (off / on)\n",
              max_forward[0], max_forward[1], speed_at_3s[0], speed_at_3s[1]);
  EXPECT_GT(max_forward[0], 9.0);
  EXPECT_LE(max_forward[1], 4.6 + 1e-9);
  EXPECT_GT(speed_at_3s[1], 9.0);
}

// Detour heading: a trunk on the line toward the goal blocks the straight corridor; the
// planner picks the smaller deviation, and keeps that side while the other side is better
// by less than the switch penalty (hysteresis), switching only beyond it.
TEST(MpcPlanner, DetourPicksTheFreeSideAndKeepsIt) {
  MpcSettings s = test::default_settings();
  // A penalty between the cases below (10 deg kept, 20 deg switched), away from the default,
  // and the corridor half-width the angles below were worked out for.
  s.detour_switch_penalty_rad = 0.2;
  s.detour_clearance_m = 0.6;
  const Eigen::Vector3d p0(0, 0, 1), dir(1, 0, 0);
  const auto trunk = [](double y) {
    return PointListSource(test::cylinder_points(4, y, 0.3, 0, 3, 16, 24), {});
  };
  // Geometry for reference: the distance of the trunk's surface to the ray at `angle`.
  const auto ray_miss = [](double angle, double y) {
    const Eigen::Vector2d d(std::cos(angle), std::sin(angle)), c(4, y);
    return std::abs(d.x() * c.y() - d.y() * c.x()) - 0.3;
  };
  MpcPlanner planner(s);
  // Trunk right of the line (y = -0.3): left needs 10 deg, right 20 deg -> left.
  const double first = planner.choose_detour(p0, dir, 3.0, 40, trunk(-0.3));
  EXPECT_NEAR(first, 2 * s.detour_step_rad, 1e-12);
  EXPECT_EQ(planner.detour_side(), 1);
  EXPECT_GE(ray_miss(first, -0.3), s.detour_clearance_m - 0.02);
  EXPECT_LT(ray_miss(first - s.detour_step_rad, -0.3), s.detour_clearance_m + 0.02);
  // Trunk left of the line (y = 0.3): right needs 10 deg, left 20 deg; 10 deg < the
  // penalty, so the side is kept.
  EXPECT_NEAR(planner.choose_detour(p0, dir, 3.0, 40, trunk(0.3)), 4 * s.detour_step_rad, 1e-12);
  EXPECT_EQ(planner.detour_side(), 1);
  // Without a remembered side the same scene goes right.
  MpcPlanner fresh(s);
  EXPECT_NEAR(fresh.choose_detour(p0, dir, 3.0, 40, trunk(0.3)), -2 * s.detour_step_rad, 1e-12);
  // Trunk at y = 0.8: right 5 deg, left 25 deg; 20 deg > the penalty -> switch.
  EXPECT_NEAR(planner.choose_detour(p0, dir, 3.0, 40, trunk(0.8)), -s.detour_step_rad, 1e-12);
  EXPECT_EQ(planner.detour_side(), -1);
  // A free line: no detour.
  EXPECT_EQ(planner.choose_detour(p0, dir, 3.0, 40, trunk(3.0)), 0.0);
}

// A beam across the whole course at the flight height, 1.5 m ahead (no horizontal heading
// up to 70 deg is free):
// after detour_pitch_blocked_steps steps the detour climbs or descends, the corridor it
// picks is free (checked against the points independently) and ends within the altitude
// limits; with limits that allow neither, the heading stays horizontal.
TEST(MpcPlanner, DetourClimbsOrDescendsPastABeamWithinTheAltitudeLimits) {
  const MpcSettings s = test::default_settings();
  std::vector<Eigen::Vector3d> pts;  // beam at x = 4, z 0.8..1.2, y -15..15, every 0.1 m
  for (double y = -15; y <= 15 + 1e-9; y += 0.1)
    for (double z = 0.8; z <= 1.2 + 1e-9; z += 0.1) pts.emplace_back(4, y, z);
  const PointListSource beam(pts, {});
  const Eigen::Vector3d p0(2.5, 0, 1), dir(1, 0, 0);
  MpcPlanner planner(s);
  planner.set_altitude_limits(0.6, 5.5);
  for (int i = 1; i < s.detour_pitch_blocked_steps; ++i) {
    planner.choose_detour(p0, dir, 3.0, 40, beam);
    EXPECT_EQ(planner.detour_pitch_rad(), 0.0) << "step " << i;
    EXPECT_EQ(planner.detour_offset_rad(), 0.0) << "nothing horizontal is free";
  }
  const double offset = planner.choose_detour(p0, dir, 3.0, 40, beam);
  const double pitch = planner.detour_pitch_rad();
  ASSERT_NE(pitch, 0.0);
  EXPECT_GT(pitch, 0.0);  // under the beam is below the altitude floor here
  EXPECT_LE(std::abs(pitch), s.detour_pitch_max_rad + 1e-9);
  const double length = s.detour_min_lookahead_m;
  const Eigen::Vector3d d(std::cos(pitch) * std::cos(offset), std::cos(pitch) * std::sin(offset),
                          std::sin(pitch));
  for (double t = s.detour_sample_m; t <= length + 1e-9; t += s.detour_sample_m)
    EXPECT_GE(beam.nearest_distance(p0 + t * d), s.detour_clearance_m - 1e-9) << t;
  EXPECT_LE(p0.z() + length * std::sin(pitch), 5.5);
  // The next smaller climb is blocked (the smallest free one was taken).
  if (pitch - s.detour_pitch_step_rad > 1e-9) {
    const double q = pitch - s.detour_pitch_step_rad;
    bool blocked = false;
    for (double t = s.detour_sample_m; t <= length + 1e-9; t += s.detour_sample_m)
      blocked =
          blocked || beam.nearest_distance(p0 + t * Eigen::Vector3d(std::cos(q), 0, std::sin(q))) <
                         s.detour_clearance_m;
    EXPECT_TRUE(blocked);
  }
  // A ceiling at 1.5 m and a floor at 0.9 m: no climb or descent ends inside; horizontal.
  MpcPlanner low(s);
  low.set_altitude_limits(0.9, 1.5);
  for (int i = 0; i < 2 * s.detour_pitch_blocked_steps; ++i)
    low.choose_detour(p0, dir, 3.0, 40, beam);
  EXPECT_EQ(low.detour_pitch_rad(), 0.0);
  // The horizon reaches beyond the tested corridor: its waypoints stay below the ceiling.
  MpcPlanner capped(s);
  capped.set_altitude_limits(0.6, 3.0);
  models::State x = models::State::Zero();
  x.segment<3>(models::kPx) = p0;
  x(models::kAz) = 9.81;
  PlanResult r;
  for (int i = 0; i < s.detour_pitch_blocked_steps; ++i) capped.plan(x, {40, 0, 1}, 5.0, beam, r);
  ASSERT_GT(capped.detour_pitch_rad(), 0.0);
  double top = 0;
  for (int k = 1; k <= capped.nlp().horizon(); ++k)
    top = std::max(top, capped.nlp().problem().waypoint_position_m[k].z());
  EXPECT_LE(top, 3.0 + 1e-9);
  EXPECT_GT(top, 2.5);  // it does climb
  // Once the line is free again the detour is horizontal and straight.
  EXPECT_EQ(planner.choose_detour(p0, dir, 3.0, 40, PointListSource()), 0.0);
  EXPECT_EQ(planner.detour_pitch_rad(), 0.0);
}

// In front of a trunk on the line at low speed the vehicle gets past it (no hovering in the
// local minimum of repulsion vs goal pull) and keeps the clearance, edge points or not.
TEST(MpcPlanner, TrunkOnTheLineIsPassedAtLowSpeed) {
  for (bool edge : {true, false}) {
    SCOPED_TRACE(edge);
    MpcSettings s = test::default_settings();
    s.edge_adjustment = edge;
    MpcPlanner planner(s);
    const PointListSource src(test::cylinder_points(4, 0, 0.3, 0, 3, 16, 24),
                              test::cylinder_points(4, 0, 0.8, 0, 3, 16, 24));
    Flight f = fly(planner, hover_at({0, 0, 1}), {12, 0, 1}, 2.0, src, 240);
    EXPECT_GE(f.min_clearance_m, s.collision_distance_m());
    EXPECT_GT(f.states.back()(models::kPx), 8.0) << "stuck in front of the trunk";
  }
}

// The planner asks nearest_distance_within only "nearer than the limit?": a source that
// answers +inf at and beyond every limit (the least a bounded search may say) flies the
// same flight to the bit as the exact source, past a trunk with detour, the edge adjustment
// and the "keep the present distance" corridor rule all in play.
class BoundedOnlySource final : public ObstacleSource {
 public:
  explicit BoundedOnlySource(const PointListSource& exact) : exact_(exact) {}
  int nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                        double* distances_m) const override {
    return exact_.nearest_obstacles(p, m, points, distances_m);
  }
  bool nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point) const override {
    return exact_.nearest_edge(p, edge_point);
  }
  double nearest_distance(const Eigen::Vector3d& p) const override {
    return exact_.nearest_distance(p);
  }
  double nearest_distance_within(const Eigen::Vector3d& p, double limit_m) const override {
    ++calls;
    const double d = exact_.nearest_distance(p);
    return d < limit_m ? d : std::numeric_limits<double>::infinity();
  }
  mutable long calls = 0;

 private:
  const PointListSource& exact_;
};

// Flies planners a (over obstacles sa) and b (over sb) side by side from a hover at
// (0, 0, 1) towards `goal` at 2 m/s, each from its own state, for `steps` steps. After
// every pair of plans the two commands and Ipopt iteration counts must be equal, and
// check(step, ra, rb) asserts whatever else the two must share. Stops at the first
// failure. Returns a's final state.
template <typename Check>
State fly_side_by_side(MpcPlanner& a, const ObstacleSource& sa, MpcPlanner& b,
                       const ObstacleSource& sb, const Eigen::Vector3d& goal, int steps,
                       const MpcSettings& s, Check check) {
  State xa = hover_at({0, 0, 1}), xb = xa;
  for (int i = 0; i < steps; ++i) {
    PlanResult ra, rb;
    a.plan(xa, goal, 2.0, sa, ra);
    b.plan(xb, goal, 2.0, sb, rb);
    EXPECT_EQ(ra.command, rb.command) << "step " << i;
    EXPECT_EQ(ra.iterations, rb.iterations) << "step " << i;
    if (::testing::Test::HasFailure()) break;
    check(i, ra, rb);
    if (::testing::Test::HasFailure()) break;
    xa = models::rk4_step(xa, ra.command, s.dt_s, s.rk4_substeps, s.model);
    xb = models::rk4_step(xb, rb.command, s.dt_s, s.rk4_substeps, s.model);
  }
  return xa;
}

TEST(MpcPlanner, BoundedDistanceQueriesFlyTheSameFlight) {
  for (const double y : {0.0, 0.5}) {
    SCOPED_TRACE(y);
    const MpcSettings s = test::default_settings();
    const PointListSource exact(test::cylinder_points(4, y, 0.3, 0, 3, 16, 24),
                                test::cylinder_points(4, y, 0.8, 0, 3, 16, 24));
    const BoundedOnlySource bounded(exact);
    MpcPlanner a(s), b(s);
    int detour_steps = 0;
    const State xa = fly_side_by_side(a, exact, b, bounded, {12, 0, 1}, 150, s,
                                      [&](int i, const PlanResult& ra, const PlanResult& rb) {
                                        ASSERT_EQ(ra.clearance_m, rb.clearance_m) << "step " << i;
                                        ASSERT_EQ(a.detour_offset_rad(), b.detour_offset_rad())
                                            << "step " << i;
                                        if (a.detour_offset_rad() != 0) ++detour_steps;
                                      });
    if (HasFailure()) return;
    EXPECT_GT(xa(models::kPx), 8.0);  // the trunk was passed
    EXPECT_GT(detour_steps, 5);
    EXPECT_GT(bounded.calls, 1000);
  }
}

// Switching off Ipopt's CPU timers (ipopt.cpu_timers) changes no answer: the same flight
// past a pillar, command for command, as with them on. (ipopt.same_structure is not part
// of this: it changes rounding, docs/mpc.md.)
TEST(MpcPlanner, NoCpuTimersFlyTheSameFlight) {
  MpcSettings fast = test::default_settings();
  fast.ipopt.cpu_timers = false;
  MpcSettings plain = fast;
  plain.ipopt.cpu_timers = true;
  const PointListSource src = pillar_source();
  MpcPlanner a(fast), b(plain);
  int iterations = 0;
  const State xa = fly_side_by_side(
      a, src, b, src, {8, 0, 1}, 120, fast,
      [&](int, const PlanResult& ra, const PlanResult&) { iterations += ra.iterations; });
  if (HasFailure()) return;
  EXPECT_GT(iterations, 120);
  EXPECT_GT(xa(models::kPx), 5.0);  // past the pillar
}

// The switch reaches Ipopt's own timer functions (our definitions take the library's
// place): off they read 0, on they read the process CPU time, which advances.
TEST(MpcPlanner, IpoptCpuTimersSwitch) {
  MpcSettings s = test::default_settings();
  s.ipopt.cpu_timers = false;
  { MpcPlanner off(s); }
  EXPECT_EQ(Ipopt::CpuTime(), 0.0);
  EXPECT_EQ(Ipopt::SysTime(), 0.0);
  s.ipopt.cpu_timers = true;
  MpcPlanner on(s);
  const double t0 = Ipopt::CpuTime();
  volatile double sink = 0;
  for (int i = 0; i < 20000000 && Ipopt::CpuTime() - t0 <= 0.0; ++i) sink = sink + 1.0;
  EXPECT_GT(Ipopt::CpuTime(), t0);
  s.ipopt.cpu_timers = false;
  MpcPlanner back(s);  // leave the process default for the tests after this one
}

// Ipopt itself calls our timer functions during a solve (the interposition takes effect in
// this binary; tests/cli/ipopt_timers.cmake checks the `kestrel` program as linked).
TEST(MpcPlanner, IpoptCallsTheInterposedTimers) {
  MpcPlanner planner(test::default_settings());
  const std::uint64_t before = ipopt_interposed_timer_calls();
  PlanResult r;
  planner.plan(hover_at({0, 0, 1}), {10, 0, 1}, 2.0, PointListSource(), r);
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(ipopt_interposed_timer_calls(), before);
}

}  // namespace
}  // namespace kestrel::mpc
