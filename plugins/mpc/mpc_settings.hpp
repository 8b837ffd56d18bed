#pragma once
// Every tunable number of the MPC (plugins/mpc/mpc.yaml, compiled in), parsed once at
// configure time. Units are in the names; the YAML file documents each value's source.
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "executive/base/params.hpp"
#include "models/point_mass/point_mass.hpp"

namespace kestrel::mpc {

constexpr int kMaxStages = 64;   // N <= kMaxStages (msg::kMaxHorizon is 64 too)
constexpr int kMaxNearest = 16;  // M <= kMaxNearest (models::ObstacleMap::kMaxNearest)

struct IpoptSettings {
  int max_iter = 10;
  double tol = 1e-4;
  double acceptable_tol = 1e-3;
  std::string mu_strategy = "monotone";
  std::string linear_solver = "ma27";  // ma27 (plugins/mpc/dense_ma27.hpp) | mumps
  double mu_init = 1e-3;
  bool warm_start = true;
  bool warm_start_duals = true;  // false: primal only (the reference's way), for comparison
  double warm_start_bound_push = 1e-6;
  double warm_start_mult_bound_push = 1e-6;
  int mumps_mem_percent = 100;
  int mumps_pivot_order = 5;
  int mumps_scaling = 0;
  int print_level = 0;
  bool reoptimize = true;
  bool same_structure =
      false;  // warm_start_same_structure on re-solves: keep MUMPS' analysis (changes rounding)
  bool cpu_timers = false;  // Ipopt's getrusage timers (mpc_planner.cpp); false: they read 0
  int mumps_permuting_scaling = 0;
  int min_refinement_steps = 0;
  int max_refinement_steps = 10;
};

struct MpcSettings {
  double horizon_s = 1.0;  // T; N = round(T / dt)
  double dt_s = 0.033;
  int rk4_substeps = 1;
  int input_block_steps = 1;  // stages sharing one input (move blocking); 1 = paper

  Eigen::Vector3d goal_m{10.0, 0.0, 1.0};
  double speed_mps = 2.0;
  double vehicle_radius_m = 0.1;
  double safe_distance_m = 0.15;

  bool edge_adjustment = true;
  int nearest_count = 3;
  int max_rounds = 3;
  int step_iterations_max = 0;  // Ipopt iterations per step over all rounds; 0: no budget
  double requery_tolerance_m = 0.05;

  Eigen::Vector3d waypoint_position_weight{0, 10, 50};  // forward, lateral, vertical
  double waypoint_yaw_weight = 100;
  Eigen::Vector3d waypoint_velocity_weight{0, 1, 1};
  Eigen::Vector3d waypoint_accel_weight{0, 1, 1};
  Eigen::Vector3d goal_position_weight{50, 50, 100};
  double goal_yaw_weight = 100;
  Eigen::Vector3d goal_velocity_weight{1, 1, 1};
  Eigen::Vector4d input_weight{0.3, 0.3, 0.5, 1.0};

  double collision_weight = 1.2;
  double collision_beta_per_m = 32;
  double repulsion_radius_m = 1.0;
  double collision_speed_smoothing_mps = 0.5;

  double accel_xy_max_mps2 = 10;
  double accel_z_min_mps2 = 5;
  double accel_z_max_mps2 = 15;
  bool exact_xy_bound = true;
  // The most forward acceleration (along the vehicle's heading, the drag feed-forward not
  // counted) the sent command asks for while the vehicle moves forward; beyond it the
  // nose-down tilt takes the level view out of the camera (docs/mpc.md "Keeping the view
  // ahead"). >= accel_xy_max_mps2 switches it off.
  double accel_forward_max_mps2 = 10;

  double brake_kp_per_s = 0.3;
  double brake_kd = 0.3;

  // Detour heading (docs/mpc.md "Detour heading"): when the straight corridor toward the
  // goal is blocked, the waypoints follow the nearest free heading instead, keeping the
  // side of the previous detour unless the other side is better by the switch penalty.
  double yaw_command_max_lead_rad = 1.5;  // |yaw_cmd - yaw| of the sent command
  bool detour_enabled = true;
  double detour_lookahead_s = 1.0;  // corridor length = max(min, speed * this)
  double detour_min_lookahead_m = 5.0;
  double detour_clearance_m = 0.8;  // corridor half-width (obstacle-point distance)
  double detour_step_rad = 0.0873;  // candidate heading spacing (5 deg)
  double detour_max_rad = 1.22;     // largest deviation from the goal heading (70 deg)
  double detour_switch_penalty_rad = 0.35;
  double detour_sample_m = 0.2;  // spacing of the corridor test points
  // 3-D detour: when no horizontal heading is free, climbing / descending headings (pitch
  // +- k * step up to max) within the altitude limits (MpcPlanner::set_altitude_limits).
  double detour_pitch_step_rad = 0.1745;  // 10 deg
  double detour_pitch_max_rad = 0.785;    // 45 deg; 0 = horizontal only
  int detour_pitch_blocked_steps = 15;    // consecutive all-blocked steps before it engages

  // Feed-forward of the plant's rotor drag R D R^T v (body-frame D), added to the sent
  // command and taken out of the measured thrust before planning; zero = off.
  Eigen::Vector3d drag_compensation_per_s{0, 0, 0};
  double warning_interval_s = 1.0;
  double max_snapshot_age_s = 0.1;  // older obstacle snapshots: brake (kStaleSnapshot)
  double max_state_age_s = 0.05;    // older state estimates: brake (kStaleState)

  IpoptSettings ipopt;

  models::PointMassParams model;

  int stages() const { return static_cast<int>(std::lround(horizon_s / dt_s)); }
  // Closer than this to an obstacle point counts as a collision (radius + d_s).
  double collision_distance_m() const { return vehicle_radius_m + safe_distance_m; }
};

// The shipped defaults (plugins/mpc/mpc.yaml) as text.
const char* mpc_default_yaml();
// The defaults as Params (source named for error messages).
Params mpc_default_params();
// Parses a full parameter map (defaults overlaid by the schedule). Throws ConfigError
// naming the key on a bad value. The point-mass model comes from its own defaults
// (models/params/point_mass.yaml).
MpcSettings load_mpc_settings(const Params& params);

}  // namespace kestrel::mpc
